# Topology at scale (filled in by the service issue): the API, workers per queue,
# Postgres and Redis. Until then the only runnable part is the CLI (`make run`).
services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_HOST_AUTH_METHOD: trust
      POSTGRES_DB: psalmv
    ports: ["5432:5432"]
  redis:
    image: redis:7
    ports: ["6379:6379"]
