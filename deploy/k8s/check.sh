#!/usr/bin/env bash
# deploy/k8s/check.sh: offline checks of the manifests (no cluster needed).
#   1. `kubectl kustomize` renders the kustomization (if kubectl is there);
#      otherwise the files are only parsed as YAML;
#   2. every object is validated against the Kubernetes OpenAPI schemas of
#      the npm package kubernetes-models (types, required fields, enums),
#      installed into a temporary folder (needs the npm registry), and
#      walked along its type declarations so unknown fields are errors;
#   3. eddy's own rules: the StatefulSet's serviceName is a headless Service,
#      selectors match the pod labels, probes are gRPC on the container port
#      (plaintext) or `eddy --server=localhost:PORT --tls-ca=... health` (TLS),
#      every file or directory a flag names is on a mounted volume,
#      --replica/--advertise use the downward-API POD_NAME/NAMESPACE, and
#      terminationGracePeriodSeconds > preStop sleep + --shutdown_grace,
#      --threads = the CPU limit, and --max_sessions x --max_particles x
#      ~100 B per particle fits the memory limit; eddy-web's Deployment has
#      a Service, /healthz probes on its http port, and reaches eddyd through
#      the headless Service over TLS with mounted files.
# Not checked: admission (quotas, policies, webhooks), the image's existence,
# scheduling, and anything that needs an API server.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d /tmp/eddy-k8s-check.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

if command -v kubectl >/dev/null && kubectl kustomize "$here" >"$tmp/all.yaml" 2>"$tmp/err"; then
  echo "check: kubectl kustomize ok ($(grep -c '^kind:' "$tmp/all.yaml") objects)"
else
  [ -s "$tmp/err" ] && cat "$tmp/err" >&2
  command -v kubectl >/dev/null && { echo "check: kubectl kustomize FAILED" >&2; exit 1; }
  echo "check: no kubectl; concatenating the kustomization's resources"
  python3 - "$here" >"$tmp/all.yaml" <<'EOF'
import sys, yaml, pathlib
d = pathlib.Path(sys.argv[1])
k = yaml.safe_load((d / "kustomization.yaml").read_text())
docs = []
for r in k["resources"]:
    for doc in yaml.safe_load_all((d / r).read_text()):
        if doc:
            if k.get("namespace") and doc["kind"] != "Namespace":
                doc.setdefault("metadata", {})["namespace"] = k["namespace"]
            docs.append(doc)
yaml.safe_dump_all(docs, sys.stdout)
EOF
fi

(cd "$tmp" && npm init -y >/dev/null && timeout 300 npm install --silent --no-audit --no-fund \
   kubernetes-models@5.1.0 js-yaml@4 >/dev/null 2>&1) \
  || { echo "check: npm install kubernetes-models failed (no registry?)" >&2; exit 1; }

cat >"$tmp/check.mjs" <<'EOF'
import fs from "fs";
import path from "path";
import yaml from "js-yaml";
const docs = yaml.loadAll(fs.readFileSync(process.argv[2], "utf8")).filter(Boolean);
let bad = 0;
const fail = (m) => { console.error("check: FAIL " + m); bad++; };
const models = {
  "v1/Namespace": (await import("kubernetes-models/v1")).Namespace,
  "v1/Service": (await import("kubernetes-models/v1")).Service,
  "apps/v1/StatefulSet": (await import("kubernetes-models/apps/v1")).StatefulSet,
  "apps/v1/Deployment": (await import("kubernetes-models/apps/v1")).Deployment,
  "policy/v1/PodDisruptionBudget": (await import("kubernetes-models/policy/v1")).PodDisruptionBudget,
};
for (const d of docs) {
  const key = `${d.apiVersion}/${d.kind}`;
  const name = `${d.kind}/${d.metadata && d.metadata.name}`;
  if (!models[key]) { fail(`${name}: no schema for ${key}`); continue; }
  try { new models[key](d).validate(); console.log(`check: schema ok ${name}`); }
  catch (e) { fail(`${name}: ${e.message}`); }
}
// Unknown fields (the schemas' validators accept them; the API server in
// strict mode does not): walk each object along the packages' type
// declarations (.d.ts: one interface per file, one property per line).
const nm = path.join(path.dirname(new URL(import.meta.url).pathname), "node_modules");
const shapes = new Map();
function shape(file) {
  if (shapes.has(file)) return shapes.get(file);
  const text = fs.readFileSync(file, "utf8");
  const imports = {};
  for (const m of text.matchAll(/^import \{ (\w+) \} from "([^"]+)";$/gm)) {
    const spec = m[2].replace(/\.js$/, "") + ".d.ts";
    imports[m[1]] = spec.startsWith(".") ? path.resolve(path.dirname(file), spec) : path.join(nm, spec);
  }
  const body = text.slice(text.indexOf("export interface")).split(/^\}/m)[0];
  const props = {};
  for (const m of body.matchAll(/^    "([^"]+)"\??: (.*?);?$/gm)) props[m[1]] = m[2];
  const s = { imports, props };
  shapes.set(file, s);
  return s;
}
function fields(obj, file, where) {
  if (obj === null || typeof obj !== "object") return;
  const s = shape(file);
  for (const [k, v] of Object.entries(obj)) {
    if (!(k in s.props)) { fail(`${where}.${k}: unknown field`); continue; }
    const t = s.props[k];
    let m = t.match(/^Array<(\w+)>$/);
    if (m && s.imports[m[1]] && Array.isArray(v)) v.forEach((e, i) => fields(e, s.imports[m[1]], `${where}.${k}[${i}]`));
    else if ((m = t.match(/^(\w+)$/)) && s.imports[m[1]]) fields(v, s.imports[m[1]], `${where}.${k}`);
  }
}
const decls = {
  "v1/Namespace": "kubernetes-models/v1/Namespace.d.ts",
  "v1/Service": "kubernetes-models/v1/Service.d.ts",
  "apps/v1/StatefulSet": "kubernetes-models/apps/v1/StatefulSet.d.ts",
  "apps/v1/Deployment": "kubernetes-models/apps/v1/Deployment.d.ts",
  "policy/v1/PodDisruptionBudget": "kubernetes-models/policy/v1/PodDisruptionBudget.d.ts",
};
for (const d of docs) {
  const decl = decls[`${d.apiVersion}/${d.kind}`];
  if (!decl) continue;
  const before = bad;
  fields(d, path.join(nm, decl), `${d.kind}/${d.metadata.name}`);
  if (bad === before) console.log(`check: no unknown fields in ${d.kind}/${d.metadata.name}`);
}
if (shapes.size < 20) fail(`only ${shapes.size} type declarations read: the field walk is broken`);

const byKind = (k) => docs.filter((d) => d.kind === k);
const subset = (sel, labels) => Object.entries(sel || {}).every(([k, v]) => labels[k] === v);
for (const sts of byKind("StatefulSet")) {
  const pod = sts.spec.template;
  const labels = pod.metadata.labels;
  const headless = byKind("Service").find((s) => s.metadata.name === sts.spec.serviceName);
  if (!headless) fail(`serviceName ${sts.spec.serviceName} is not a Service here`);
  else if (headless.spec.clusterIP !== "None") fail(`Service ${headless.metadata.name} is not headless`);
  if (!subset(sts.spec.selector.matchLabels, labels)) fail("StatefulSet selector does not match its pods");
  for (const s of byKind("Service").filter((s) => s.metadata.labels["app.kubernetes.io/name"] === "eddyd"))
    if (!subset(s.spec.selector, labels)) fail(`Service ${s.metadata.name} selects no eddyd pod`);
  for (const p of byKind("PodDisruptionBudget"))
    if (!subset(p.spec.selector.matchLabels, labels)) fail(`PDB ${p.metadata.name} selects no eddyd pod`);
  const c = pod.spec.containers.find((c) => c.name === "eddyd");
  const port = (c.ports || []).find((p) => p.name === "grpc").containerPort;

  const env = Object.fromEntries((c.env || []).map((e) => [e.name, e.valueFrom && e.valueFrom.fieldRef && e.valueFrom.fieldRef.fieldPath]));
  if (env.POD_NAME !== "metadata.name" || env.NAMESPACE !== "metadata.namespace") fail("POD_NAME/NAMESPACE are not from the downward API");
  const arg = (f) => { const a = (c.args || []).find((a) => a.startsWith(`--${f}=`)); return a && a.slice(f.length + 3); };
  // gRPC probes on the port, or (TLS: the kubelet's gRPC probe is
  // plaintext only) `eddy --server=localhost:PORT ... health` over TLS.
  const tls = (c.args || []).some((a) => a.startsWith("--tls_cert="));
  for (const probe of ["startupProbe", "readinessProbe", "livenessProbe"]) {
    const p = c[probe];
    const cmd = p && p.exec ? (p.exec.command || []).join(" ") : "";
    const ok = p && ((p.grpc && p.grpc.port === port && !tls) ||
      (cmd.includes(`eddy --server=localhost:${port}`) && / health$/.test(cmd) &&
       (!tls || cmd.includes("--tls-ca="))));
    if (!ok) fail(`${probe} is neither gRPC on ${port} (plaintext) nor eddy health on localhost:${port}${tls ? " with --tls-ca" : ""}`);
  }
  // Every file a flag names lies in a mounted volume.
  for (const f of ["tls_cert", "tls_key", "tls_client_ca", "auth_tokens", "state_dir"]) {
    const v = arg(f);
    if (v && !(c.volumeMounts || []).some((m) => v === m.mountPath || v.startsWith(m.mountPath + "/")))
      fail(`--${f}=${v} is not on a mounted volume`);
  }
  if (arg("replica") !== "$(POD_NAME)") fail("--replica is not $(POD_NAME)");
  const adv = `$(POD_NAME).${sts.spec.serviceName}.$(NAMESPACE).svc.cluster.local:${port}`;
  if (arg("advertise") !== adv) fail(`--advertise is not ${adv}`);
  const grace = Number(arg("shutdown_grace") || 5);
  const pre = c.lifecycle && c.lifecycle.preStop;
  const sleep = pre ? (pre.sleep ? pre.sleep.seconds : Number((pre.exec.command || [])[1] || 0)) : 0;
  const tgps = pod.spec.terminationGracePeriodSeconds;
  if (!(tgps > sleep + grace)) fail(`terminationGracePeriodSeconds ${tgps} <= preStop ${sleep} + grace ${grace}`);
  else console.log(`check: terminationGracePeriodSeconds ${tgps} > preStop ${sleep}s + --shutdown_grace ${grace}s`);
  if (!c.resources || !c.resources.requests || !c.resources.limits) fail("no resource requests/limits");
  const units = { Ki: 2 ** 10, Mi: 2 ** 20, Gi: 2 ** 30, K: 1e3, M: 1e6, G: 1e9 };
  const mem = String(c.resources.limits.memory || "").match(/^(\d+)(Ki|Mi|Gi|K|M|G)?$/);
  const worst = Number(arg("max_sessions") || 64) * Number(arg("max_particles") || 2e6) * 100;
  if (!mem) fail("no memory limit");
  else if (worst > Number(mem[1]) * (units[mem[2]] || 1))
    fail(`--max_sessions x --max_particles x 100 B = ${worst / 2 ** 30} GiB > memory limit ${c.resources.limits.memory}`);
  const threads = Number(arg("threads") || 0);
  if (threads && String(c.resources.limits.cpu) !== String(threads)) fail(`--threads ${threads} != cpu limit ${c.resources.limits.cpu}`);
}
// eddy-web: a Service selecting its pods, HTTP probes on its port, --server
// naming the headless eddyd Service (so session ids route to pod names) with
// TLS trusting the mounted CA and a mounted token.
for (const dep of byKind("Deployment")) {
  const pod = dep.spec.template;
  const labels = pod.metadata.labels;
  if (!subset(dep.spec.selector.matchLabels, labels)) fail(`Deployment ${dep.metadata.name} selector does not match its pods`);
  if (!byKind("Service").some((s) => subset(s.spec.selector, labels) && Object.keys(s.spec.selector || {}).length))
    fail(`no Service selects the ${dep.metadata.name} pods`);
  const c = pod.spec.containers[0];
  const arg = (f) => { const a = (c.args || []).find((a) => a.startsWith(`--${f}=`)); return a && a.slice(f.length + 3); };
  const http = (c.ports || []).find((p) => p.name === "http");
  if (!http) fail(`${dep.metadata.name}: no port named http`);
  if (arg("listen") !== `0.0.0.0:${http && http.containerPort}`) fail(`${dep.metadata.name}: --listen is not 0.0.0.0:${http && http.containerPort}`);
  for (const probe of ["readinessProbe", "livenessProbe"]) {
    const p = c[probe];
    if (!(p && p.httpGet && p.httpGet.path === "/healthz" && (p.httpGet.port === "http" || p.httpGet.port === (http && http.containerPort))))
      fail(`${dep.metadata.name}: ${probe} is not GET /healthz on the http port`);
  }
  const headless = byKind("Service").find((s) => s.spec.clusterIP === "None");
  const server = arg("server") || "";
  if (!headless || !server.startsWith(`${headless.metadata.name}.$(NAMESPACE).svc.cluster.local:`))
    fail(`${dep.metadata.name}: --server=${server} is not the headless eddyd Service`);
  const env = Object.fromEntries((c.env || []).map((e) => [e.name, e.valueFrom && e.valueFrom.fieldRef && e.valueFrom.fieldRef.fieldPath]));
  if (env.NAMESPACE !== "metadata.namespace") fail(`${dep.metadata.name}: NAMESPACE is not from the downward API`);
  for (const f of ["tls-ca", "tls-cert", "tls-key", "token-file"]) {
    const v = arg(f);
    if (v && !(c.volumeMounts || []).some((m) => v.startsWith(m.mountPath + "/")))
      fail(`${dep.metadata.name}: --${f}=${v} is not on a mounted volume`);
  }
  if (!arg("tls-ca")) fail(`${dep.metadata.name}: no --tls-ca (eddyd serves TLS only)`);
  if (!c.resources || !c.resources.limits) fail(`${dep.metadata.name}: no resource limits`);
  else console.log(`check: Deployment ${dep.metadata.name} ok`);
}
if (!byKind("StatefulSet").length) fail("no StatefulSet");
if (!byKind("Deployment").length) fail("no Deployment (eddy-web)");
if (!byKind("PodDisruptionBudget").length) fail("no PodDisruptionBudget");
if (bad) process.exit(1);
console.log("check: all ok");
EOF
node "$tmp/check.mjs" "$tmp/all.yaml"
