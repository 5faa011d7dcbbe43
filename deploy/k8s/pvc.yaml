# The shared volume every opcycle Job mounts at /shared: the pipeline, the logs it names and the
# output folder (/shared/out). ReadWriteMany: the shards of a step run on several nodes at once.
# Set storageClassName to a class of your cluster that offers ReadWriteMany (NFS, CephFS, EFS, ...).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: opcycle-shared
  labels:
    app.kubernetes.io/name: opcycle
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 20Gi
