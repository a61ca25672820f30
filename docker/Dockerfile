# gipsy-cosim: dolfinx 0.9 + LIGGGHTS 3.8 in one Python, from the same package list and install
# script as the debootstrap tree that docker/env.sh builds on hosts without Docker.
# Build from the repository root:  docker build -t gipsy-cosim -f docker/Dockerfile .
# Check the stack:                 docker run --rm gipsy-cosim gipsy doctor
FROM debian:trixie-slim
COPY docker/packages.txt docker/install.sh /opt/gipsy-docker/
RUN bash /opt/gipsy-docker/install.sh /opt/gipsy-docker/packages.txt /opt/gipsy-venv
ENV PATH=/opt/gipsy-venv/bin:$PATH \
    OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader \
    OMPI_MCA_rmaps_base_oversubscribe=1
COPY . /mnt/src
WORKDIR /mnt/src
RUN bash docker/enter-venv.sh gipsy --version
# The default command reproduces the paper's two examples into the mounted folder /out:
#   docker run --rm -v "$PWD/out:/out" gipsy-cosim
CMD ["bash", "tools/reproduce", "/out"]
