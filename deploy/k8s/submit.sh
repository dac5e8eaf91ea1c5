#!/usr/bin/env bash
# Runs a drumdrive study on Kubernetes (>= 1.29): applies the Indexed Job of
# deploy/k8s/study-job.yaml with N shards, waits until it is complete, then runs the
# summarize Job and waits for it, and prints its output (the study's summary).
#
#   IMAGE=registry.example.org/drumdrive:0.1.0 deploy/k8s/submit.sh SCENARIO NAME N
#
# NAME (lower-case letters, digits, '-', at most 40 characters) names the Jobs, the ConfigMap
# holding SCENARIO, and the output directory /results/NAME on the claim drumdrive-results.
# Environment: IMAGE (required: built from deploy/Dockerfile), PARALLELISM (pods at once,
# default N), THREADS (CPUs per pod, default 8), BACKEND (cpu or gpu, default cpu), TIMEOUT
# (per wait, default 168h). Submitting the same NAME again replaces the Jobs; with --resume
# the shards already complete exit at once and only the missing ones are integrated.
set -euo pipefail

usage() {
    echo "usage: IMAGE=IMAGE $0 SCENARIO NAME N" >&2
    exit 2
}
[[ $# -eq 3 ]] || usage
[[ -f $1 ]] || { echo "$0: no scenario file $1" >&2; usage; }
[[ $2 =~ ^[a-z0-9]([-a-z0-9]{0,38}[a-z0-9])?$ ]] ||
    { echo "$0: NAME must be a DNS label of at most 40 characters, not '$2'" >&2; usage; }
[[ $3 =~ ^[1-9][0-9]*$ ]] || { echo "$0: N must be a positive integer, not '$3'" >&2; usage; }
: "${IMAGE:?set IMAGE to the drumdrive image (docker build -f deploy/Dockerfile .)}"
scenario=$1 NAME=$2 N=$3
PARALLELISM=${PARALLELISM:-$N} THREADS=${THREADS:-8} BACKEND=${BACKEND:-cpu}
TIMEOUT=${TIMEOUT:-168h}
manifest=$(dirname "$(realpath -e "${BASH_SOURCE[0]}")")/study-job.yaml

render() {
    sed -e "s|\${NAME}|$NAME|g" -e "s|\${N}|$N|g" -e "s|\${PARALLELISM}|$PARALLELISM|g" \
        -e "s|\${IMAGE}|$IMAGE|g" -e "s|\${THREADS}|$THREADS|g" -e "s|\${BACKEND}|$BACKEND|g" \
        "$manifest"
}

# Waits until job/$1 is Complete (status 0) or Failed (status 1).
wait_job() {
    kubectl wait --for=condition=complete --timeout="$TIMEOUT" "job/$1" >/dev/null 2>&1 &
    local complete=$!
    kubectl wait --for=condition=failed --timeout="$TIMEOUT" "job/$1" >/dev/null 2>&1 &
    local failed=$!
    wait -n "$complete" "$failed" || true
    kill "$complete" "$failed" 2>/dev/null || true
    [[ $(kubectl get "job/$1" -o 'jsonpath={.status.conditions[?(@.type=="Complete")].status}') == True ]]
}

kubectl create configmap "drumdrive-scenario-$NAME" --from-file=scenario.toml="$scenario" \
    --dry-run=client -o yaml | kubectl apply -f -
# A Job's pod template is immutable: remove an earlier submission of NAME, pods first.
kubectl delete job --ignore-not-found --cascade=foreground \
    "drumdrive-study-$NAME" "drumdrive-summarize-$NAME"
render | kubectl apply -f - -l drumdrive/step=study
echo "study job drumdrive-study-$NAME: $N shards, output /results/$NAME on claim drumdrive-results"
if ! wait_job "drumdrive-study-$NAME"; then
    failed=$(kubectl get "job/drumdrive-study-$NAME" -o 'jsonpath={.status.failedIndexes}')
    echo "$0: job drumdrive-study-$NAME did not complete (failed indexes: ${failed:-none});" \
        "see kubectl logs, then run $0 again with the same arguments" >&2
    exit 1
fi
render | kubectl apply -f - -l drumdrive/step=summarize
echo "summarize job drumdrive-summarize-$NAME"
status=0
wait_job "drumdrive-summarize-$NAME" || status=1
kubectl logs "job/drumdrive-summarize-$NAME"
exit "$status"
