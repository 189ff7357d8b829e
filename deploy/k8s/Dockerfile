# The celltwin release binary in a slim Debian image. Build from the repository's root:
#
#   docker build -f deploy/k8s/Dockerfile --build-arg CELLTWIN_GIT_COMMIT=$(git rev-parse HEAD) -t celltwin .
#
# The commit is informative (shards are told apart by the binary's digest); without it the
# image's build reports `unknown`. Worlds and robots are embedded in the binary and also copied
# to /opt/celltwin, the working directory, so `worlds/...` paths resolve either way.
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
ARG CELLTWIN_GIT_COMMIT=unknown
ENV CELLTWIN_GIT_COMMIT=${CELLTWIN_GIT_COMMIT}
RUN cargo build --release --locked -p celltwin \
 && strip --strip-debug target/release/celltwin \
 && cp target/release/celltwin /usr/local/bin/celltwin

FROM debian:bookworm-slim
COPY --from=build /usr/local/bin/celltwin /usr/local/bin/celltwin
COPY worlds /opt/celltwin/worlds
COPY robots /opt/celltwin/robots
WORKDIR /opt/celltwin
USER 65532:65532
ENTRYPOINT ["/usr/local/bin/celltwin"]
CMD ["--help"]
