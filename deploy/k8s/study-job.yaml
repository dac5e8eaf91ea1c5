# A drumdrive study as a Kubernetes Indexed Job (Kubernetes >= 1.29 for backoffLimitPerIndex):
# pod K runs shard K of N (Kubernetes sets JOB_COMPLETION_INDEX = K) and writes
# /results/${NAME}/instances/part-K-of-${N}.parquet on a ReadWriteMany claim; a second Job runs
# `drumdrive summarize` once the first is complete (Kubernetes has no dependencies between Jobs).
# deploy/k8s/submit.sh fills in ${NAME}, ${N}, ${PARALLELISM}, ${IMAGE}, ${THREADS} and
# ${BACKEND}, creates the ConfigMap drumdrive-scenario-${NAME} holding scenario.toml, and
# applies the objects labelled drumdrive/step=study, then those labelled summarize.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: drumdrive-results
  labels:
    drumdrive/step: study
spec:
  accessModes: [ReadWriteMany]       # every pod of the Job writes its part into one directory
  # storageClassName: nfs-csi        # a class that provides ReadWriteMany (NFS, CephFS, EFS, ...)
  resources:
    requests:
      storage: 20Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: drumdrive-study-${NAME}
  labels:
    drumdrive/step: study
spec:
  completionMode: Indexed
  completions: ${N}                  # N shards, indices 0 .. N-1
  parallelism: ${PARALLELISM}        # pods running at once
  backoffLimitPerIndex: 2            # retries of one shard; the others go on
  template:
    spec:
      restartPolicy: Never           # required by backoffLimitPerIndex
      containers:
        - name: study
          image: ${IMAGE}
          args: [study, /scenario/scenario.toml, --out, /results/${NAME},
                 --shard, auto, --shards, "${N}", --resume,
                 --threads, "${THREADS}", --backend, "${BACKEND}"]
          resources:
            requests:
              cpu: "${THREADS}"
            # limits:
            #   nvidia.com/gpu: 1      # with BACKEND=gpu (the image exposes Vulkan to the driver)
          volumeMounts:
            - {name: results, mountPath: /results}
            - {name: scenario, mountPath: /scenario, readOnly: true}
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: drumdrive-results
        - name: scenario
          configMap:
            name: drumdrive-scenario-${NAME}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: drumdrive-summarize-${NAME}
  labels:
    drumdrive/step: summarize
spec:
  backoffLimit: 0                    # summarize checks and reports; a retry finds the same
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: summarize
          image: ${IMAGE}
          args: [summarize, /results/${NAME}]
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: drumdrive-results
