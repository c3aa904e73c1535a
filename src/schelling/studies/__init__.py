"""Studies built on the models: measurements that answer one question each."""
