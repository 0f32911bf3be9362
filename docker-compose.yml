# flightid service: `docker compose up --build`, then http://localhost:8000
# Data (database, uploads, results) live in the named volume `flightid-data` (SQLite WAL needs a
# local disk or a named volume, never a network share).
services:
  api:
    build:
      context: .
      dockerfile: Dockerfile
    image: flightid:0.1.0
    ports:
      - "8000:8000"
    environment:
      FLIGHTID_DATA_DIR: /data
    volumes:
      - flightid-data:/data
    restart: unless-stopped

volumes:
  flightid-data: {}
