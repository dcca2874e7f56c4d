# Formation in a container: Debian 12 with the packages scripts/setup.sh installs (the same as
# on a host), the project built and installed into /usr/local. docker/compose.yaml runs one
# container per robot and one for the launcher, monitor and leader; docker/entrypoint.sh is
# their entrypoint (docs/deployment.md, "Containers").
#
#   docker build -f docker/Dockerfile -t formation .     (from the repository's top)
FROM debian:12
COPY . /formation
WORKDIR /formation
RUN rm -rf build \
 && scripts/setup.sh \
 && cmake --install build --prefix /usr/local \
 && rm -rf /var/lib/apt/lists/*
ENV FORMATION_BIN=/usr/local/bin
ENTRYPOINT ["/formation/docker/entrypoint.sh"]
CMD ["join"]
