# Step 4 of 4: the fuel distributions and run-report.json from what the shards wrote. Apply once
# opcycle-simulate is Complete.
apiVersion: batch/v1
kind: Job
metadata:
  name: opcycle-aggregate
  labels:
    app.kubernetes.io/name: opcycle
    app.kubernetes.io/component: aggregate
spec:
  completions: 1
  parallelism: 1
  backoffLimit: 2
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: opcycle
          operator: In
          values: [1, 2]
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
  template:
    metadata:
      labels:
        app.kubernetes.io/name: opcycle
        app.kubernetes.io/component: aggregate
    spec:
      restartPolicy: Never # required by podFailurePolicy
      containers:
        - name: opcycle
          image: opcycle:latest # the image of deploy/Containerfile, pushed to your registry
          workingDir: /shared
          env:
            - name: OPCYCLE_PIPELINE
              value: /shared/pipelines/demo.toml # your pipeline on the shared volume
          command: ["opcycle", "run", "$(OPCYCLE_PIPELINE)", "--aggregate", "--out", "/shared/out"]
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
