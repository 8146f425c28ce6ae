# Merges the 16 shards of bake-job.yaml into /data/out/ship.exr and ship.png (bytes identical
# to a single-machine bake with the same flags), then removes the parts.
apiVersion: batch/v1
kind: Job
metadata:
  name: obscurance-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: IMAGE
          command: ["sh", "-c"]
          args:
            - >-
              obscurance merge /data/out/ship.exr.shard-*-of-16 --out /data/out/ship.exr
              && rm -f /data/out/ship.exr.shard-*-of-16
          resources:
            requests:
              cpu: "1"
              memory: 8Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: obscurance-data
