apiVersion: v1
kind: Namespace
metadata:
  name: eddy
  labels:
    app.kubernetes.io/part-of: eddy
