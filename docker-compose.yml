# The service at scale: Postgres, Redis, the API, and one worker per queue group.
# The same topology runs as local processes in tests/service/test_celery_end_to_end.py
# (postgres+redis case), and tests/service/test_topology.py keeps the two in step.
x-psalmv: &psalmv
  build: .
  image: psalmv:latest
  environment:
    PSALMV_DATABASE_URL: postgresql://postgres@postgres:5432/psalmv
    PSALMV_BROKER_URL: redis://redis:6379/0
    PSALMV_DATA_DIR: /var/lib/psalmv
  volumes:
    - psalmv-data:/var/lib/psalmv

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_HOST_AUTH_METHOD: trust
      POSTGRES_DB: psalmv
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "postgres"]
      interval: 2s
      retries: 30

  redis:
    image: redis:7
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 2s
      retries: 30

  api:
    <<: *psalmv
    # Runs the migrations, then serves; the workers wait until it is healthy.
    command: ["psalmv", "serve", "--host", "0.0.0.0", "--port", "8000", "--no-workers"]
    ports: ["8000:8000"]
    depends_on:
      postgres: {condition: service_healthy}
      redis: {condition: service_healthy}
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/readyz')"]
      interval: 2s
      retries: 30

  worker-default:
    <<: *psalmv
    command: ["psalmv", "worker", "--queues", "default,llm", "--name", "default"]
    depends_on:
      api: {condition: service_healthy}

  worker-env:
    <<: *psalmv
    command: ["psalmv", "worker", "--queues", "env", "--name", "env"]
    depends_on:
      api: {condition: service_healthy}

  worker-planner:
    <<: *psalmv
    command: ["psalmv", "worker", "--queues", "planner", "--name", "planner"]
    depends_on:
      api: {condition: service_healthy}

volumes:
  psalmv-data:
