# qdstard in a container (Debian 12), as the unprivileged user qdstard. Inside the container it
# listens on 0.0.0.0, so it runs with TLS and tokens: it refuses to start without the certificates,
# and with an empty user table. Build, then make a test CA and the first user (an admin):
#   docker build -f deploy/Dockerfile -t qdstard .
#   bash deploy/make_certs.sh certs && sudo chown 10001 certs/server.key   # the key stays 0600, the container's user's
#   docker run --rm -v qdstar-data:/data --entrypoint qdstard qdstard user add admin --admin --data /data
# Run, published on this machine's loopback only (drop "127.0.0.1:" to publish on every interface):
#   docker run -d -p 127.0.0.1:50051:50051 -v qdstar-data:/data -v "$PWD/certs:/certs:ro" qdstard
#   qdstar --tls-ca certs/ca.pem --token TOKEN list
# Plaintext without tokens (trying it out on a machine of your own only):
#   docker run -d -p 127.0.0.1:50051:50051 -v qdstar-data:/data qdstard --listen 0.0.0.0:50051 --insecure
FROM debian:12 AS build
WORKDIR /src
COPY . .
RUN bash deploy/setup.sh build

FROM debian:12
RUN apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libhdf5-103-1 libsqlite3-0 libgomp1 libcivetweb1 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/server/qdstard /src/build/client/qdstar /usr/local/bin/
RUN useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin qdstard && mkdir -p /data && chown qdstard /data
USER qdstard
VOLUME /data
EXPOSE 50051
ENV OMP_WAIT_POLICY=PASSIVE
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/qdstard", "serve", "--data", "/data"]
CMD ["--listen", "0.0.0.0:50051", "--tls-cert", "/certs/server.pem", "--tls-key", "/certs/server.key"]
