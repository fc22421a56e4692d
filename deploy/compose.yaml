# One host: eddyd, the browser gateway, and an example client run.
#   docker compose -f deploy/compose.yaml up --build      (or podman compose)
# The client waits until eddyd's health check passes, runs a few eddy
# commands and exits; eddyd keeps serving on localhost:50051 and eddy-web
# on http://localhost:8080/ (the session list; create one there).
services:
  eddyd:
    image: eddy:latest
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    command: ["--listen=0.0.0.0:50051", "--shutdown_grace=10", "--state_dir=/var/lib/eddy",
              "--metrics_listen=0.0.0.0:9464"]
    volumes:
      - eddy-state:/var/lib/eddy  # sessions survive `compose down`/`up` and restarts
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9464:9464"   # Prometheus metrics: http://localhost:9464/metrics
    init: false                 # eddyd is PID 1 and handles SIGTERM itself
    stop_signal: SIGTERM
    stop_grace_period: 20s      # > --shutdown_grace (10 s): no SIGKILL mid-drain
    healthcheck:                # same as the image's HEALTHCHECK
      test: ["CMD", "eddy", "--server=localhost:50051", "--timeout=2", "health"]
      interval: 5s
      timeout: 3s
      retries: 3
      start_period: 5s
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  eddy-web:
    image: eddy:latest          # the same image ships eddy-web
    depends_on:
      eddyd:
        condition: service_healthy
    entrypoint: ["eddy-web"]
    command: ["--listen=0.0.0.0:8080", "--server=eddyd:50051"]
    ports:
      - "127.0.0.1:8080:8080"
    init: false                 # eddy-web handles SIGTERM itself (exits 0)
    stop_signal: SIGTERM
    healthcheck:                # GET /healthz with bash's /dev/tcp (no curl in the image)
      test: ["CMD", "bash", "-c",
             "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /healthz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q '^ok' <&3"]
      interval: 10s
      timeout: 3s
      retries: 3
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  client:
    image: eddy:latest
    depends_on:
      eddyd:
        condition: service_healthy
    environment:
      EDDY_SERVER: eddyd:50051
    entrypoint: ["/bin/sh", "-ec"]
    command:
      - |
        eddy health
        id=$$(eddy session create)
        echo "created $$id"
        eddy watch "$$id" --frames 5
        eddy session delete "$$id"
    read_only: true
    cap_drop: [ALL]
    restart: "no"

volumes:
  eddy-state: {}
