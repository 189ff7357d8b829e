# The volume every shard writes its shard-IIII-of-NNNN/ directory to, and the merge reads
# (ReadWriteMany: the shards' pods may run on different nodes). Use a storage class of the
# cluster that offers ReadWriteMany (NFS, CephFS, a cloud file share).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: celltwin-data
  labels:
    app.kubernetes.io/name: celltwin
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 2Gi
