# flightid API service. Not exercised on the development machines (no Docker engine there);
# docker-compose.yml is validated offline against the compose specification by the tests.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    FLIGHTID_DATA_DIR=/data \
    FLIGHTID_FRONTEND_DIR=/app/frontend \
    NUMBA_CACHE_DIR=/var/cache/flightid/numba

WORKDIR /app
COPY . /app
# The service runs as an unprivileged user that owns only the data directory: the code and the
# Python environment are root's and read-only to it, so no upload can alter them.
RUN pip install -c constraints.txt .[postgresql,s3,dask] \
    && groupadd --system --gid 10001 flightid \
    && useradd --system --uid 10001 --gid flightid --home-dir /data --no-create-home --shell /usr/sbin/nologin flightid \
    && mkdir -p /data \
    && chown flightid:flightid /data \
    && chmod 0750 /data \
    && mkdir -p /var/cache/flightid/numba \
    && chown flightid:flightid /var/cache/flightid/numba

USER flightid:flightid
# the stitch kernels compiled once into the image (numba writes its cache only to a folder it
# may write: this one, the service user's, outside the code and the data)
RUN python -c "from flightid.stitch.kernel import warm; warm()"
VOLUME ["/data"]
EXPOSE 8000
CMD ["flightid", "serve", "--host", "0.0.0.0", "--port", "8000", "--data-dir", "/data"]
