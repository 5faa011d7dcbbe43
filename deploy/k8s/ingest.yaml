# Step 1 of 4: ingest, one pod per shard K = JOB_COMPLETION_INDEX of N = completions. Apply after
# pvc.yaml; run.sh applies the four steps in order, each after the previous has completed.
apiVersion: batch/v1
kind: Job
metadata:
  name: opcycle-ingest
  labels:
    app.kubernetes.io/name: opcycle
    app.kubernetes.io/component: ingest
spec:
  completionMode: Indexed
  completions: 3 # N: the number of shards; equal to the N of --shard below (run.sh --render N sets both)
  parallelism: 3 # shards running at once (at most N)
  # Each index (shard) is retried on its own; a failed shard does not stop the others, and the Job
  # fails when every index has ended and one of them has failed.
  backoffLimitPerIndex: 2
  podFailurePolicy:
    rules:
      # opcycle's own failures are deterministic (1: some inputs failed, reported; 2: usage or
      # configuration error): a retry would fail the same way.
      - action: FailIndex
        onExitCodes:
          containerName: opcycle
          operator: In
          values: [1, 2]
      # A node drained or a pod pre-empted: retry without counting it.
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
  template:
    metadata:
      labels:
        app.kubernetes.io/name: opcycle
        app.kubernetes.io/component: ingest
    spec:
      restartPolicy: Never # required by podFailurePolicy
      containers:
        - name: opcycle
          image: opcycle:latest # the image of deploy/Containerfile, pushed to your registry
          workingDir: /shared
          env:
            # Set by the Job controller in Indexed Jobs; named here so that $(JOB_COMPLETION_INDEX)
            # below expands on every Kubernetes version that has Indexed Jobs.
            - name: JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
            - name: OPCYCLE_PIPELINE
              value: /shared/pipelines/demo.toml # your pipeline on the shared volume
          command: ["opcycle", "run", "$(OPCYCLE_PIPELINE)", "--shard", "$(JOB_COMPLETION_INDEX)/3", "--step", "ingest", "--out", "/shared/out"]
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: shared
              mountPath: /shared
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: opcycle-shared
