# The drumdrive release binary on Debian 12 (bookworm-slim), for Kubernetes Jobs and Slurm
# containers. Build from the repository root:
#
#   docker build -f deploy/Dockerfile -t drumdrive .
#   docker run --rm -v "$PWD:/w" -w /w drumdrive study scenarios/seam-inclusions.toml --out /w/seam
#
# GPU nodes: the Vulkan loader (libvulkan1) finds the NVIDIA driver that the NVIDIA container
# toolkit mounts, which it mounts for Vulkan only with the "graphics" capability (the default
# set, compute and utility, does not expose Vulkan): `docker run --gpus all ...`. Nodes without
# a GPU get Mesa's lavapipe, a CPU implementation of Vulkan, so `--backend gpu` still runs.

FROM rust:1-bookworm AS build
WORKDIR /src
# Only what the build reads; .git gives the files' drumdrive.git_commit.
COPY Cargo.toml Cargo.lock build.rs ./
COPY .git .git
COPY src src
COPY shaders shaders
COPY benches benches
COPY tests tests
COPY assets assets
RUN cargo build --release --locked

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends libvulkan1 mesa-vulkan-drivers \
    && rm -rf /var/lib/apt/lists/*
ENV NVIDIA_DRIVER_CAPABILITIES=compute,utility,graphics
COPY --from=build /src/target/release/drumdrive /usr/local/bin/drumdrive
ENTRYPOINT ["drumdrive"]
