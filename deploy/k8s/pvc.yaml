# The data directory: the store (SQLite, WAL) and every run's folder.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: debris-data
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 50Gi
