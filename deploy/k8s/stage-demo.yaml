# Optional, for the demo only: copies the image's pipelines/, sample_logs/ and data/ onto the shared
# volume, never overwriting (cp --update=none: coreutils >= 9.3, as in the image's Debian trixie),
# so that /shared/pipelines/demo.toml and the logs it names are there.
# With your own fleet, put your pipeline and logs on the volume instead (e.g. kubectl cp into a pod
# that mounts it) and point OPCYCLE_PIPELINE at the pipeline in the four step Jobs.
apiVersion: batch/v1
kind: Job
metadata:
  name: opcycle-stage-demo
  labels:
    app.kubernetes.io/name: opcycle
    app.kubernetes.io/component: stage-demo
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app.kubernetes.io/name: opcycle
        app.kubernetes.io/component: stage-demo
    spec:
      restartPolicy: Never
      containers:
        - name: opcycle
          image: opcycle:latest
          workingDir: /shared
          command: ["cp", "-r", "--update=none", "/opt/opcycle/pipelines", "/opt/opcycle/sample_logs", "/opt/opcycle/data", "/shared/"]
          volumeMounts:
            - name: shared
              mountPath: /shared
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: opcycle-shared
