# Headless Service: gives every StatefulSet pod a stable DNS name
# <pod>.eddyd.<namespace>.svc.cluster.local (session calls go to the owning
# pod) and lists all ready pods' IPs under eddyd.<namespace>.svc.cluster.local
# (clients round-robin stateless calls over them: dns:/// + round_robin).
apiVersion: v1
kind: Service
metadata:
  name: eddyd
  labels:
    app.kubernetes.io/name: eddyd
    app.kubernetes.io/part-of: eddy
spec:
  clusterIP: None
  # Pods are published only once ready, and leave DNS as soon as they start
  # terminating (NOT_SERVING), so new streams stop arriving first.
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: eddyd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
    # For a Prometheus Operator ServiceMonitor (endpoints role), as an
    # alternative to the pods' scrape annotations.
    - name: metrics
      port: 9464
      targetPort: metrics
      protocol: TCP
      appProtocol: http
---
# Regular ClusterIP Service for clients that cannot balance per call (one
# address; kube-proxy balances per TCP connection, so a single long-lived
# gRPC channel sticks to one replica). Stateless calls only: session calls
# must go to the owning pod's name.
apiVersion: v1
kind: Service
metadata:
  name: eddyd-any
  labels:
    app.kubernetes.io/name: eddyd
    app.kubernetes.io/part-of: eddy
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: eddyd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
