# Voluntary disruptions (node drains, cluster upgrades) take down at most one
# replica at a time; its sessions end (they are in memory), the rest carry on.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: eddyd
  labels:
    app.kubernetes.io/name: eddyd
    app.kubernetes.io/part-of: eddy
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: eddyd
