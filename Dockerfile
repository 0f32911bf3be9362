# flightid API service. Not exercised on the development machines (no Docker engine there);
# docker-compose.yml is validated offline against the compose specification by the tests.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    FLIGHTID_DATA_DIR=/data \
    FLIGHTID_FRONTEND_DIR=/app/frontend

WORKDIR /app
COPY . /app
RUN pip install -c constraints.txt .[postgresql,s3,dask] \
    && mkdir -p /data

VOLUME ["/data"]
EXPOSE 8000
CMD ["flightid", "serve", "--host", "0.0.0.0", "--port", "8000", "--data-dir", "/data"]
