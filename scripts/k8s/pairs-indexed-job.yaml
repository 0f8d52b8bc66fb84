# A partitioned pair-cache build as a Kubernetes Indexed Job: pod K runs worker K of N
# (JOB_COMPLETION_INDEX), all writing into one shared volume; then run the merge once:
#   kubectl apply -f scripts/k8s/pairs-indexed-job.yaml
#   kubectl wait --for=condition=complete job/timclr-pairs --timeout=24h
#   kubectl run timclr-merge --rm -i --image=IMAGE --overrides=... -- \
#     sh -c 'timclr pairs merge /out/worker-0 ... /out/worker-7 --out /out/cache'
# IMAGE is an image with timclr installed; the PVC "timclr-data" holds the NTU release at /ntu
# and the output at /out (ReadWriteMany). A pod that is evicted restarts and resumes its worker.
apiVersion: batch/v1
kind: Job
metadata:
  name: timclr-pairs
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: worker
          image: IMAGE
          command: ["sh", "-c"]
          args:
            - >-
              timclr pairs build --root /ntu --out /out/worker-$JOB_COMPLETION_INDEX
              --worker $JOB_COMPLETION_INDEX --workers 8 --threads 8 --delta-t 50 --size 256
          resources:
            requests: {cpu: "8", memory: 16Gi}
          volumeMounts:
            - {name: data, mountPath: /ntu, subPath: ntu, readOnly: true}
            - {name: data, mountPath: /out, subPath: out}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: timclr-data}
