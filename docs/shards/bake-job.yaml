# An obscurance bake split over 16 pods as a Kubernetes Indexed Job: each pod gets its shard
# number in JOB_COMPLETION_INDEX and writes /data/out/ship.exr.shard-K-of-16 on the shared
# volume (atomically: a retried pod rewrites its part). Run merge-job.yaml once this Job is
# complete:
#   kubectl apply -f bake-job.yaml
#   kubectl wait --for=condition=complete job/obscurance-bake --timeout=6h
#   kubectl apply -f merge-job.yaml
# IMAGE is a placeholder for an image of yours with the obscurance binary on its PATH.
apiVersion: batch/v1
kind: Job
metadata:
  name: obscurance-bake
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: bake
          image: IMAGE
          command: ["sh", "-c"]
          args:
            - >-
              exec obscurance bake /data/assets/ship.obj
              --lightmap 4096 --out /data/out/ship.exr --padding 4
              --samples 16x16 --seed 0 --quiet --threads "${CPUS}"
              --shard "${JOB_COMPLETION_INDEX}/16"
          env:
            # One thread per requested CPU (without it, one per core of the node).
            - name: CPUS
              valueFrom:
                resourceFieldRef:
                  resource: requests.cpu
                  divisor: "1"
          resources:
            requests:
              cpu: "32"
              memory: 8Gi
            limits:
              memory: 8Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: obscurance-data
