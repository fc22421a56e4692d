# eddy-web: the browser gateway, stateless, scaled separately from eddyd.
# Each pod is a gRPC client of eddyd (TLS, trusting the CA of the eddyd-tls
# Secret; an operator's bearer token from the eddy-web-token Secret, since
# the page's pause/step/rate buttons call UpdateSession/StepSession) and
# follows session ids to their owning replica
# (eddyd-1/s-... -> eddyd-1.eddyd.<ns>.svc.cluster.local:50051).
# Browsers reach it through the Service below (HTTP and WebSocket on one
# port): put an Ingress or a port-forward in front of it.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: eddy-web
  labels:
    app.kubernetes.io/name: eddy-web
    app.kubernetes.io/part-of: eddy
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: eddy-web
  template:
    metadata:
      labels:
        app.kubernetes.io/name: eddy-web
        app.kubernetes.io/part-of: eddy
    spec:
      terminationGracePeriodSeconds: 10
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001              # the mounted Secrets are readable by eddy-web
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: eddy-web
          image: eddy:latest    # set by kustomization.yaml (images:); the image ships eddy-web
          imagePullPolicy: IfNotPresent
          command: ["eddy-web"]
          env:
            - name: NAMESPACE
              valueFrom:
                fieldRef:
                  fieldPath: metadata.namespace
          args:
            - --listen=0.0.0.0:8080
            - --server=eddyd.$(NAMESPACE).svc.cluster.local:50051
            - --tls-ca=/etc/eddy/tls/ca.crt
            - --token-file=/etc/eddy/token/token
          volumeMounts:
            - name: tls
              mountPath: /etc/eddy/tls
              readOnly: true
            - name: token
              mountPath: /etc/eddy/token
              readOnly: true
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          # /healthz answers while the gateway serves; it does not call eddyd
          # (an eddyd outage shows on the page, it is no reason to restart).
          readinessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 1
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          resources:
            # Per browser: two frames (one in flight, one pending); per
            # watched (session, options): one upstream stream and its frame.
            requests:
              cpu: 500m
              memory: 128Mi
            limits:
              cpu: "1"
              memory: 512Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
      volumes:
        - name: tls
          secret:
            secretName: eddyd-tls
            items:
              - key: ca.crt         # only the CA, never eddyd's key
                path: ca.crt
            defaultMode: 0440
        - name: token
          secret:
            secretName: eddy-web-token   # key "token": an operator token of eddyd-tokens
            defaultMode: 0440
---
apiVersion: v1
kind: Service
metadata:
  name: eddy-web
  labels:
    app.kubernetes.io/name: eddy-web
    app.kubernetes.io/part-of: eddy
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: eddy-web
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
