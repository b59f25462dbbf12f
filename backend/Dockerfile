# Backend and worker image (the same image; compose picks the command). Build from the repository root.
FROM node:20-bookworm-slim AS page
WORKDIR /src/frontend
COPY frontend/package.json frontend/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY frontend/ ./
COPY docs/protocol-vectors.json /src/docs/protocol-vectors.json
RUN npm run build

FROM python:3.11-slim-bookworm
# EGL/OSMesa through Mesa: offscreen MuJoCo rendering on a CPU-only host
RUN apt-get update && apt-get install -y --no-install-recommends \
      libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 libosmesa6 \
    && rm -rf /var/lib/apt/lists/*
# torch: point PIP_EXTRA_INDEX_URL at a CPU wheel index to avoid the multi-GB CUDA build on CPU-only hosts
ARG PIP_EXTRA_INDEX_URL=""
ENV PIP_EXTRA_INDEX_URL=${PIP_EXTRA_INDEX_URL} PIP_NO_CACHE_DIR=1 PYTHONUNBUFFERED=1 \
    FRONTEND_DIST=/app/frontend/dist DATA_DIR=/data MUJOCO_GL=egl
WORKDIR /app
COPY backend/ backend/
COPY worker/ worker/
COPY assets/ assets/
COPY docs/protocol-vectors.json docs/protocol-vectors.json
RUN pip install ./backend ./worker
# compile the retargeter's numba kernels into the image (numba caches them beside the installed module), so the
# first live session does not spend seconds compiling in its first control step
RUN python -c "from vrdagger.retarget.retargeter import Retargeter; Retargeter('xhand_right'); Retargeter('parallel_gripper')"
COPY --from=page /src/frontend/dist /app/frontend/dist
VOLUME ["/data"]
EXPOSE 8000
CMD ["vrdagger", "up", "--no-worker"]
