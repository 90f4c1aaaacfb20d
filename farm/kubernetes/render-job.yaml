# A luz farm render on Kubernetes: an Indexed Job whose completion index i renders part
# i mod PARTS of frame FIRST_FRAME + i div PARTS, writing to a shared volume; merge-job.yaml
# then merges each frame (Kubernetes has no job dependencies: apply it once this Job is
# complete, see farm/README.md).
#
#   kubectl apply -f farm/kubernetes/render-job.yaml
#   kubectl wait --for=condition=complete job/luz-render --timeout=24h
#   kubectl apply -f farm/kubernetes/merge-job.yaml
#
# Edit: the image (any image with `luz` on PATH), completions = frames × PARTS, parallelism
# (pods at once), the resources (luz runs --threads = the CPU request), the env values, and the
# claim: a ReadWriteMany volume holding the scene (with its meshes and textures) under
# /farm/scene and receiving the parts under /farm/out.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: luz-farm
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: luz-render
spec:
  completionMode: Indexed
  completions: 8          # frames × PARTS: 2 frames × 4 parts
  parallelism: 8
  backoffLimitPerIndex: 2 # retry a failed part on its own (Kubernetes ≥ 1.29)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: luz
          image: registry.example.org/luz:0.1.0
          env:
            - name: SCENE
              value: /farm/scene/turntable.xml
            - name: PARTS
              value: "4"
            - name: FIRST_FRAME
              value: "0"
            - name: FRAME_DEFINE   # the scene's <default> selecting the frame; "" for one frame
              value: frame
            - name: THREADS
              valueFrom:
                resourceFieldRef:
                  resource: requests.cpu
            - name: LUZ_OPTIONS    # luz render options: --spp 4096, or --time 50m
              value: --spp 4096
          # JOB_COMPLETION_INDEX is set by Kubernetes for Indexed Jobs.
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              part=$((JOB_COMPLETION_INDEX % PARTS))
              frame=$((FIRST_FRAME + JOB_COMPLETION_INDEX / PARTS))
              mkdir -p /farm/out/frame-$frame
              define=""
              if [ -n "$FRAME_DEFINE" ]; then define="-D $FRAME_DEFINE=$frame"; fi
              exec luz render "$SCENE" --part "$part/$PARTS" --threads "$THREADS" -q \
                $define $LUZ_OPTIONS -o /farm/out/frame-$frame/part-$part.exr
          resources:
            requests:
              cpu: "4"
              memory: 4Gi
            limits:
              cpu: "4"
              memory: 4Gi
          volumeMounts:
            - name: farm
              mountPath: /farm
      volumes:
        - name: farm
          persistentVolumeClaim:
            claimName: luz-farm
