# The page: a static production build, consumed by backend/Dockerfile (also usable alone behind any server).
FROM node:20-bookworm-slim AS build
WORKDIR /src/frontend
COPY frontend/package.json frontend/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY frontend/ ./
COPY docs/protocol-vectors.json /src/docs/protocol-vectors.json
RUN npm run build

FROM scratch AS dist
COPY --from=build /src/frontend/dist /dist
