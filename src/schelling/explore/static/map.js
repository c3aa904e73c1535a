// The map view of Model B on a 2D graph of patches (frames of kind "map").
//
// A frame of the run's first record carries the geometry (patch centres in the unit square,
// and either a map's polygons or a lattice's edges and cell size), which the page keeps
// (mapGeometry: set it where frames arrive, as frames may be replaced before they are drawn);
// every frame carries the densities alpha (first n floats) and beta (next n). Each patch is coloured by its mix of A,
// B and vacancies, as explore/patches_run.py's mix_colours does for exported pictures.
"use strict";

const MAP_COLOURS = {a: [0xc0, 0x39, 0x2b], b: [0x5d, 0xad, 0xe2], v: [0xee, 0xee, 0xee]};
let mapGeometry = null;

function mapColour(alpha, beta) {
  const v = Math.max(0, 1 - alpha - beta);
  const c = [0, 1, 2].map((k) => Math.round(alpha * MAP_COLOURS.a[k] + beta * MAP_COLOURS.b[k]
                                            + v * MAP_COLOURS.v[k]));
  return `rgb(${Math.min(255, c[0])},${Math.min(255, c[1])},${Math.min(255, c[2])})`;
}

// head: {kind: "map", n, geometry?}; payload: Float32Array of 2n densities; the canvas is sized
// to its box (a square, at most 720 CSS pixels)
function drawMap(head, payload, canvas, box) {
  if (head.geometry) mapGeometry = head.geometry;
  const g = mapGeometry;
  if (!g) return;
  const f = payload instanceof Float32Array ? payload :
    new Float32Array(payload.buffer, payload.byteOffset, payload.byteLength / 4);
  const n = head.n;
  const cssW = Math.min(((box || canvas.parentElement) || canvas).clientWidth || 600, 720);
  const cssH = cssW;
  const dpr = window.devicePixelRatio || 1;
  canvas.classList.add("smooth");
  if (canvas.width !== Math.round(cssW * dpr) || canvas.height !== Math.round(cssH * dpr)) {
    canvas.width = Math.round(cssW * dpr); canvas.height = Math.round(cssH * dpr);
  }
  canvas.style.width = cssW + "px"; canvas.style.height = cssH + "px";
  const ctx = canvas.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, cssW, cssH);
  const pad = 10, size = Math.min(cssW, cssH) - 2 * pad;
  const X = (p) => pad + p[0] * size, Y = (p) => pad + (1 - p[1]) * size;  // y up
  if (g.polygons) {
    ctx.strokeStyle = "#333333"; ctx.lineWidth = 0.5;
    for (let i = 0; i < n; i++) {
      ctx.fillStyle = mapColour(f[i], f[n + i]);
      for (const ring of g.polygons[i]) {
        ctx.beginPath();
        ring.forEach((p, k) => (k ? ctx.lineTo(X(p), Y(p)) : ctx.moveTo(X(p), Y(p))));
        ctx.closePath(); ctx.fill(); ctx.stroke();
      }
    }
  } else {
    ctx.strokeStyle = "#cccccc"; ctx.lineWidth = 0.5;
    ctx.beginPath();
    for (const [i, j] of g.edges) {
      ctx.moveTo(X(g.centres[i]), Y(g.centres[i])); ctx.lineTo(X(g.centres[j]), Y(g.centres[j]));
    }
    ctx.stroke();
    const r = Math.max(2, 0.45 * g.cell * size);
    for (let i = 0; i < n; i++) {
      ctx.fillStyle = mapColour(f[i], f[n + i]);
      ctx.beginPath(); ctx.arc(X(g.centres[i]), Y(g.centres[i]), r, 0, 2 * Math.PI); ctx.fill();
    }
  }
}

if (typeof module !== "undefined") module.exports = {drawMap, mapColour};
