# flightid under two compose profiles:
#   docker compose --profile embedded up --build    the API with its job workers on SQLite (as before)
#   docker compose --profile cluster up --build     the API, a worker pool, PostgreSQL, a Dask
#                                                   scheduler and workers, the file store on a volume
# then http://localhost:8000. SQLite (embedded) needs a local disk or a named volume, never a
# network share. The cluster's API and worker pool share the database and the file store
# (FLIGHTID_STORE_URL on the named volume `flightid-store`); a pipeline job's per-point tasks run
# on the Dask workers, which need neither (a task carries its records). The same topology without
# Docker is started by tests/api/test_cluster.py.
x-flightid: &flightid
  build:
    context: .
    dockerfile: Dockerfile
  image: flightid:0.1.0
  restart: unless-stopped

x-cluster-env: &cluster-env
  FLIGHTID_DATA_DIR: /data
  FLIGHTID_DATABASE_URL: postgresql+psycopg://flightid:flightid@postgres:5432/flightid
  FLIGHTID_STORE_URL: file:///store
  FLIGHTID_EXECUTOR: dask
  FLIGHTID_SCHEDULER: tcp://dask-scheduler:8786

services:
  api:
    <<: *flightid
    profiles: ["embedded"]
    ports:
      - "8000:8000"
    environment:
      FLIGHTID_DATA_DIR: /data
    volumes:
      - flightid-data:/data

  postgres:
    image: postgres:15
    profiles: ["cluster"]
    environment:
      POSTGRES_USER: flightid
      POSTGRES_PASSWORD: flightid
      POSTGRES_DB: flightid
    volumes:
      - flightid-pg:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "flightid"]
      interval: 5s
      retries: 12
    restart: unless-stopped

  dask-scheduler:
    <<: *flightid
    profiles: ["cluster"]
    command: ["dask", "scheduler", "--host", "0.0.0.0", "--port", "8786", "--no-dashboard"]

  dask-worker:
    <<: *flightid
    profiles: ["cluster"]
    command: ["dask", "worker", "tcp://dask-scheduler:8786", "--nthreads", "1", "--no-dashboard"]
    depends_on: [dask-scheduler]
    deploy:
      replicas: 2

  api-cluster:
    <<: *flightid
    profiles: ["cluster"]
    command: ["flightid", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0"]
    ports:
      - "8000:8000"
    environment: *cluster-env
    volumes:
      - flightid-cluster-data:/data
      - flightid-store:/store
    depends_on:
      postgres:
        condition: service_healthy
      dask-scheduler:
        condition: service_started

  worker-pool:
    <<: *flightid
    profiles: ["cluster"]
    command: ["flightid", "worker", "--workers", "2"]
    environment: *cluster-env
    volumes:
      - flightid-worker-data:/data
      - flightid-store:/store
    depends_on:
      api-cluster:
        condition: service_started

volumes:
  flightid-data: {}
  flightid-pg: {}
  flightid-store: {}
  flightid-cluster-data: {}
  flightid-worker-data: {}
