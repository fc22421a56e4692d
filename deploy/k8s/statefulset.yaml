# eddyd replicas. A StatefulSet for stable pod names (eddyd-0, eddyd-1, ...):
# a session lives in one replica's memory and its id names that replica
# (--replica=$(POD_NAME) -> "eddyd-1/s-..."), so clients can always find it.
# Each replica checkpoints its sessions to its own PersistentVolume (the
# volumeClaimTemplate "state", mounted at --state_dir): a pod that is
# restarted or rescheduled gets the same volume back and restores them.
# eddyd serves TLS only and requires bearer tokens: both come from Secrets
# the operator creates before applying (README, "Kubernetes: deploy/k8s/"):
#   eddyd-tls     tls.crt, tls.key (SANs: *.eddyd.<ns>.svc.cluster.local,
#                 eddyd.<ns>.svc.cluster.local, eddyd-any.<ns>.svc.cluster.local)
#                 and ca.crt (the CA that signed it; the probes trust it)
#   eddyd-tokens  tokens (lines of TOKEN ROLE NAME)
# After a Secret changes (the kubelet updates the mounted files within a
# minute or so), `kubectl exec eddyd-N -- sh -c 'kill -HUP 1'` makes that
# replica re-read them without a restart.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: eddyd
  labels:
    app.kubernetes.io/name: eddyd
    app.kubernetes.io/part-of: eddy
spec:
  serviceName: eddyd            # the headless Service: pod DNS names
  replicas: 3
  podManagementPolicy: Parallel # replicas are independent: start/stop together
  updateStrategy:
    type: RollingUpdate
  selector:
    matchLabels:
      app.kubernetes.io/name: eddyd
  template:
    metadata:
      labels:
        app.kubernetes.io/name: eddyd
        app.kubernetes.io/part-of: eddy
      # Prometheus' kubernetes_sd "pod" role (and most Helm charts' default
      # scrape config) keeps pods with these annotations. The endpoint is
      # plain HTTP without auth: a NetworkPolicy may restrict port 9464 to
      # the monitoring namespace. The dashboard: deploy/grafana/.
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      # > preStop (5 s) + --shutdown_grace (10 s) + margin.
      terminationGracePeriodSeconds: 30
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001              # the state volume is writable by eddyd
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      # Spread replicas over nodes: losing a node loses only its sessions.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: eddyd
      containers:
        - name: eddyd
          image: eddy:latest    # set by kustomization.yaml (images:)
          imagePullPolicy: IfNotPresent
          env:
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: NAMESPACE
              valueFrom:
                fieldRef:
                  fieldPath: metadata.namespace
          # The image's ENTRYPOINT is eddyd; these replace its CMD.
          args:
            - --listen=0.0.0.0:50051
            - --replica=$(POD_NAME)
            - --advertise=$(POD_NAME).eddyd.$(NAMESPACE).svc.cluster.local:50051
            - --threads=2               # = the CPU limit
            - --shutdown_grace=10
            - --max_sessions=16          # x --max_particles x ~100 B < the memory limit
            - --max_particles=1000000
            - --state_dir=/var/lib/eddy  # the "state" volume below
            - --checkpoint_interval=10
            - --tls_cert=/etc/eddy/tls/tls.crt
            - --tls_key=/etc/eddy/tls/tls.key
            - --auth_tokens=/etc/eddy/tokens/tokens
            - --metrics_listen=0.0.0.0:9464
          volumeMounts:
            - name: state
              mountPath: /var/lib/eddy
            - name: tls
              mountPath: /etc/eddy/tls
              readOnly: true
            - name: tokens
              mountPath: /etc/eddy/tokens
              readOnly: true
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          # grpc.health.v1 (served by eddyd, open without a token; NOT_SERVING
          # once SIGTERM arrives). The kubelet's own gRPC probe cannot speak
          # TLS, so the probes run the image's eddy CLI over TLS to localhost.
          startupProbe:
            exec:
              command: &health
                - sh
                - -c
                - >-
                  exec eddy --server=localhost:50051 --timeout=2
                  --tls-ca=/etc/eddy/tls/ca.crt
                  --tls-server-name=eddyd.$NAMESPACE.svc.cluster.local health
            periodSeconds: 1
            timeoutSeconds: 3
            failureThreshold: 30
          readinessProbe:
            exec:
              command: *health
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 1
          livenessProbe:
            exec:
              command: *health
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            # Let endpoints/DNS drop this pod before eddyd stops accepting
            # (SIGTERM follows the hook). On Kubernetes >= 1.30 the built-in
            # `sleep: {seconds: 5}` action does the same without exec.
            preStop:
              exec:
                command: ["sleep", "5"]
          resources:
            # CPU = simulation workers (--threads); memory = sessions x
            # particles x bytes per particle (see deploy/README-deploy.md).
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
      volumes:
        - name: tls
          secret:
            secretName: eddyd-tls
            defaultMode: 0440     # readable by fsGroup 10001 (eddyd), no one else
        - name: tokens
          secret:
            secretName: eddyd-tokens
            defaultMode: 0440
  # One volume per replica, kept across restarts and rescheduling. Size:
  # --max_sessions x --max_particles x up to 60 B (inertial double: positions,
  # velocities and ages in 8 bytes, generations in 4) = 16 x 1M x 60 B = 1 GB
  # at most, plus a temporary copy while one session's checkpoint is written.
  volumeClaimTemplates:
    - metadata:
        name: state
        labels:
          app.kubernetes.io/name: eddyd
          app.kubernetes.io/part-of: eddy
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 2Gi
