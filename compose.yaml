# Two uavplan replicas sharing one Redis (AOF on). `docker compose up --build`, then the viewer
# and the API at http://127.0.0.1:8080 (replica a) and http://127.0.0.1:8081 (replica b): a job
# created on one is read, followed, exported and cancelled on either.
#
# The replicas are published on the host's loopback only and run with protected mode off: a
# container sees its clients through the Docker bridge, never as loopback. Before opening the
# ports to a network, mount an API keys file (UAVPLAN_API_KEYS_FILE) and turn protected mode on.
# Redis is not published at all and requires a password (set REDIS_PASSWORD).
services:
  redis:
    image: redis:7-bookworm
    command: ["redis-server", "--appendonly", "yes", "--appendfsync", "everysec",
              "--requirepass", "${REDIS_PASSWORD:-change-me}"]
    volumes:
      - redis-data:/data
    healthcheck:
      test: ["CMD-SHELL", "redis-cli -a \"$${REDIS_PASSWORD:-change-me}\" --no-auth-warning ping | grep -q PONG"]
      interval: 5s
      timeout: 3s
      retries: 10
    environment:
      REDIS_PASSWORD: ${REDIS_PASSWORD:-change-me}

  replica-a: &replica
    build: .
    depends_on:
      redis:
        condition: service_healthy
    environment:
      UAVPLAN_STORE: redis://:${REDIS_PASSWORD:-change-me}@redis:6379/0
      UAVPLAN_LEASE_TIMEOUT: "30"
      UAVPLAN_PROTECTED_MODE: "off"
      UAVPLAN_SHUTDOWN_GRACE: "8"
    ports:
      - "127.0.0.1:8080:8080"

  replica-b:
    <<: *replica
    ports:
      - "127.0.0.1:8081:8080"

volumes:
  redis-data:
