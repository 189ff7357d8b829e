# Joins the shards of celltwin-batch into /data/batch/episodes.jsonl and summary.json (and the
# recording, if the shards recorded): the files the unsharded run writes. Apply it once
# job/celltwin-batch is complete; it refuses missing, unfinished or mismatched shards (exit 2),
# so it cannot publish a partial batch. Same image as the shards: merge checks the build.
apiVersion: batch/v1
kind: Job
metadata:
  name: celltwin-merge
  labels:
    app.kubernetes.io/name: celltwin
    app.kubernetes.io/component: merge
spec:
  backoffLimit: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: celltwin
        app.kubernetes.io/component: merge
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
        - name: merge
          image: celltwin:latest
          imagePullPolicy: IfNotPresent
          args: ["merge", "/data/batch"]
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: celltwin-data
