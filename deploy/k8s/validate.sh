#!/bin/bash
# Checks the manifests of this directory offline:
#  1. against the Kubernetes API's JSON schemas, strictly (unknown fields are errors), with
#     kubernetes-validate from PyPI (installed into a virtualenv on first use), for Kubernetes
#     1.29 (the first with backoffLimitPerIndex) and 1.37;
#  2. for what the schemas cannot see: the Indexed Job's CELLTWIN_SHARDS equals its
#     completions, the merge reads the --out the shards write, and all pods mount the claim.
#
#   deploy/k8s/validate.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv=${VENV:-${TMPDIR:-/tmp}/celltwin-kubernetes-validate}
if [ ! -x "$venv/bin/kubernetes-validate" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q 'kubernetes-validate==1.37.0'
fi
for version in 1.29.0 1.37.0; do
  echo "== kubernetes-validate --strict -k $version"
  "$venv/bin/kubernetes-validate" --strict -k "$version" "$here"/*.yaml
done
echo "== consistency"
"$venv/bin/python" - "$here" <<'PY'
import sys, pathlib, yaml

here = pathlib.Path(sys.argv[1])
docs = {d["metadata"]["name"]: d for f in sorted(here.glob("*.yaml")) for d in yaml.safe_load_all(f.read_text()) if d}
errors = []
def check(ok, message):
    print(("ok    " if ok else "ERROR ") + message)
    if not ok:
        errors.append(message)

batch, merge, pvc = docs["celltwin-batch"], docs["celltwin-merge"], docs["celltwin-data"]
spec = batch["spec"]
check(spec.get("completionMode") == "Indexed", "celltwin-batch is an Indexed Job")
shard = spec["template"]["spec"]["containers"][0]
env = {e["name"]: e.get("value") for e in shard.get("env", [])}
check(env.get("CELLTWIN_SHARDS") == str(spec["completions"]), f"CELLTWIN_SHARDS={env.get('CELLTWIN_SHARDS')} equals completions={spec['completions']}")
check(spec.get("parallelism", 1) <= spec["completions"], "parallelism <= completions")
args = shard["args"]
check(args[0] == "run" and "--out" in args, "the shards run `celltwin run ... --out DIR`")
out = args[args.index("--out") + 1]
margs = merge["spec"]["template"]["spec"]["containers"][0]["args"]
check(margs == ["merge", out], f"the merge reads the shards' --out ({out})")
check(shard["image"] == merge["spec"]["template"]["spec"]["containers"][0]["image"], "shards and merge run the same image (merge checks the build)")
for job in (batch, merge):
    pod = job["spec"]["template"]["spec"]
    claims = [v["persistentVolumeClaim"]["claimName"] for v in pod["volumes"] if "persistentVolumeClaim" in v]
    mounted = [m["mountPath"] for c in pod["containers"] for m in c.get("volumeMounts", [])]
    check(claims == [pvc["metadata"]["name"]] and any(out.startswith(m.rstrip("/") + "/") for m in mounted), f"{job['metadata']['name']} mounts {pvc['metadata']['name']} above {out}")
    check(pod.get("restartPolicy") == "Never", f"{job['metadata']['name']}: restartPolicy Never")
check("ReadWriteMany" in pvc["spec"]["accessModes"], "the claim is ReadWriteMany (shards on several nodes)")
sys.exit(1 if errors else 0)
PY
