# UNTESTED: Kubernetes cannot be run where torpl is tested (see
# explore-job.yaml); only the YAML is checked.
#
# The merge of contrib/k8s/explore-job.yaml's shards: apply it once the
# Indexed Job torpl-explore is complete (see the steps there). It writes
# /out/merged.json (byte-identical to the unsharded `torpl explore --format
# json`) and /out/merged.txt, and prints the human table to its log.
# `torpl explore merge` fails (exit 2) naming the shard index when a shard is
# missing or duplicated, and so does this Job.
apiVersion: batch/v1
kind: Job
metadata:
  name: torpl-explore-merge
spec:
  completions: 1
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.com/torpl:latest # the same image as the shards
          env:
            - name: NO_COLOR
              value: "1"
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              torpl explore merge /out/shard-*.jsonl --format json >/out/.merged.json.tmp
              torpl explore merge /out/shard-*.jsonl --format human >/out/.merged.txt.tmp
              mv -f /out/.merged.txt.tmp /out/merged.txt
              mv -f /out/.merged.json.tmp /out/merged.json
              cat /out/merged.txt
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              cpu: "1"
              memory: 2Gi
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: torpl-explore-out
