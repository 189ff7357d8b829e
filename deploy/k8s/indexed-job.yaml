# A sharded celltwin batch: one pod per index runs `celltwin run` on its shard. celltwin reads
# the index from JOB_COMPLETION_INDEX (set by Kubernetes in Indexed Jobs) and the number of
# shards from CELLTWIN_SHARDS, which must equal `completions`. Shard I writes
# /data/batch/shard-IIII-of-NNNN/ on the shared volume, atomically; a retried index (a pod that
# failed, or was evicted) overwrites its own shard and nothing else.
#
#   kubectl apply -f pvc.yaml -f indexed-job.yaml
#   kubectl wait --for=condition=complete --timeout=6h job/celltwin-batch
#   kubectl apply -f merge-job.yaml
#
# backoffLimitPerIndex needs Kubernetes 1.29 or later (GA in 1.33).
apiVersion: batch/v1
kind: Job
metadata:
  name: celltwin-batch
  labels:
    app.kubernetes.io/name: celltwin
    app.kubernetes.io/component: shard
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  maxFailedIndexes: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: celltwin
        app.kubernetes.io/component: shard
    spec:
      restartPolicy: Never
      # The image runs as 65532; fsGroup makes the volume writable to it where the volume
      # type honours fsGroup (for NFS, give the export to that uid or group instead).
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        runAsGroup: 65532
        fsGroup: 65532
      containers:
        - name: shard
          image: celltwin:latest
          imagePullPolicy: IfNotPresent
          args: ["run", "worlds/kr16_stereo.toml", "--episodes", "40", "--out", "/data/batch", "--threads", "2", "--no-record"]
          env:
            - name: CELLTWIN_SHARDS
              value: "4"
            # The prepared-cell cache on the claim (the image's user has no writable home): a
            # retried index, and the next batch of the same world and build, skip preparing.
            - name: XDG_CACHE_HOME
              value: /data/cache
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
            limits:
              memory: 8Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: celltwin-data
