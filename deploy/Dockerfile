# qdstard in a container (Debian 12). Build: docker build -f deploy/Dockerfile -t qdstard .
# Run:   docker run -d -p 50051:50051 -v qdstar-data:/data qdstard
FROM debian:12 AS build
WORKDIR /src
COPY . .
RUN bash deploy/setup.sh build

FROM debian:12
RUN apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libhdf5-103-1 libsqlite3-0 libgomp1 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/server/qdstard /src/build/client/qdstar /usr/local/bin/
VOLUME /data
EXPOSE 50051
ENV OMP_WAIT_POLICY=PASSIVE
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/qdstard", "serve", "--data", "/data", "--listen", "0.0.0.0:50051"]
