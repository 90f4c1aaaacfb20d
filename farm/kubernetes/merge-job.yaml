# Merges each frame of render-job.yaml once that Job is complete: completion index f merges
# /farm/out/frame-F/part-*.exr into /farm/out/frame-F.exr and its PNG preview.
#
#   kubectl wait --for=condition=complete job/luz-render --timeout=24h
#   kubectl apply -f farm/kubernetes/merge-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: luz-merge
spec:
  completionMode: Indexed
  completions: 2          # frames
  parallelism: 2
  backoffLimit: 0         # a refused merge (missing or foreign parts) will not succeed on retry
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: luz
          image: registry.example.org/luz:0.1.0
          env:
            - name: FIRST_FRAME
              value: "0"
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              frame=$((FIRST_FRAME + JOB_COMPLETION_INDEX))
              exec luz merge /farm/out/frame-$frame/part-*.exr -o /farm/out/frame-$frame.exr
          resources:
            requests:
              cpu: "1"
              memory: 2Gi
          volumeMounts:
            - name: farm
              mountPath: /farm
      volumes:
        - name: farm
          persistentVolumeClaim:
            claimName: luz-farm
