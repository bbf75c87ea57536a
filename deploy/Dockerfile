# qdstard in a container (Debian 12), as the unprivileged user qdstard. Build:
#   docker build -f deploy/Dockerfile -t qdstard .
# Run, published on this machine's loopback only (inside the container it must listen on 0.0.0.0, in
# plaintext: --insecure):
#   docker run -d -p 127.0.0.1:50051:50051 -v qdstar-data:/data qdstard
# With TLS (certificates in ./certs, e.g. from deploy/make_certs.sh), on every interface:
#   docker run -d -p 50051:50051 -v qdstar-data:/data -v "$PWD/certs:/certs:ro" qdstard \
#     --listen 0.0.0.0:50051 --tls-cert /certs/server.pem --tls-key /certs/server.key
FROM debian:12 AS build
WORKDIR /src
COPY . .
RUN bash deploy/setup.sh build

FROM debian:12
RUN apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libhdf5-103-1 libsqlite3-0 libgomp1 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/server/qdstard /src/build/client/qdstar /usr/local/bin/
RUN useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin qdstard && mkdir -p /data && chown qdstard /data
USER qdstard
VOLUME /data
EXPOSE 50051
ENV OMP_WAIT_POLICY=PASSIVE
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/qdstard", "serve", "--data", "/data"]
CMD ["--listen", "0.0.0.0:50051", "--insecure"]
