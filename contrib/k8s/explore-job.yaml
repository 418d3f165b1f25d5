# UNTESTED: Kubernetes cannot be run on the machine torpl is developed and
# tested on, so this manifest has never been applied to a cluster. Only its
# YAML is checked (.ci/slurm: it parses, and `completions` equals SHARDS).
# The Slurm recipe in contrib/slurm/, which is the same protocol, is tested
# on a real (single-node) Slurm.
#
# `torpl explore` in N shards as a Kubernetes Indexed Job (issue 14): the same
# shard protocol as the Slurm job array, with the pod's completion index
# JOB_COMPLETION_INDEX (0..N-1) in place of SLURM_ARRAY_TASK_ID. Pod K runs
#
#   torpl explore "$EXPERIMENT" --shard K/N --format jsonl > /out/shard-K.jsonl
#
# on a shared volume (the PVC below); once the Job is complete, the Job in
# merge-job.yaml joins the shards (`torpl explore merge`).
#
# To use it:
#   1. Build an image with torpl on its PATH and the experiment with what it
#      names (its cell file and programs) under /experiments, and put its
#      name in both Jobs' `image:`.
#   2. Set N in three places: `completions`, `parallelism` (how many pods run
#      at once, at most N) and the SHARDS variable.
#   3. kubectl apply -f contrib/k8s/explore-job.yaml
#      kubectl wait --for=condition=complete job/torpl-explore --timeout=2h
#      kubectl apply -f contrib/k8s/merge-job.yaml
#      kubectl wait --for=condition=complete job/torpl-explore-merge --timeout=10m
#      kubectl logs job/torpl-explore-merge      # the human table
#   Kubernetes has no dependency between Jobs, hence the wait between them.
#   To run again, delete both Jobs (kubectl delete job torpl-explore
#   torpl-explore-merge) and the shard files on the volume.
---
# The shared volume: every shard pod writes its file here, the merge reads
# them all. ReadWriteMany, since the pods may run on different nodes; a
# cluster whose storage has no ReadWriteMany class needs e.g. an NFS volume.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: torpl-explore-out
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: torpl-explore
spec:
  # Indexed: pod K gets JOB_COMPLETION_INDEX=K, 0-based as torpl's shards
  # are, and the Job is complete when every index has succeeded once.
  completionMode: Indexed
  completions: 4
  parallelism: 4
  # Retries of failed pods, over all indices, before the Job fails. A retried
  # index writes its shard again; the rename below makes that atomic.
  backoffLimit: 4
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: registry.example.com/torpl:latest # your image (step 1)
          env:
            - name: EXPERIMENT
              value: /experiments/tooling-vs-torque.explore.toml
            # N: must equal `completions` above.
            - name: SHARDS
              value: "4"
            # rayon's threads on the pod's CPU limit (rounded up to whole
            # cores), as RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK in Slurm.
            - name: RAYON_NUM_THREADS
              valueFrom:
                resourceFieldRef:
                  containerName: shard
                  resource: limits.cpu
                  divisor: "1"
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              k=$JOB_COMPLETION_INDEX
              echo "shard $k/$SHARDS of $EXPERIMENT, $RAYON_NUM_THREADS thread(s)"
              # Written under a temporary name and renamed on success, so that
              # a pod that fails leaves no truncated shard for the merge.
              torpl explore "$EXPERIMENT" --shard "$k/$SHARDS" --format jsonl >"/out/.shard-$k.jsonl.$HOSTNAME"
              mv -f "/out/.shard-$k.jsonl.$HOSTNAME" "/out/shard-$k.jsonl"
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 4Gi
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: torpl-explore-out
