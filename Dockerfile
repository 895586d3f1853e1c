# CoachLab study server. Data lives in the /data volume (SQLite by default).
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 \
    COACHLAB_DATABASE_URL=sqlite:////data/coachlab.db \
    COACHLAB_DATA_DIR=/data

RUN useradd --create-home --uid 1000 coachlab && mkdir /data && chown coachlab /data
WORKDIR /app
COPY pyproject.toml README.md ./
COPY server ./server
COPY study ./study
COPY analysis ./analysis
COPY static ./static
# a normal install: static/ is package data, installed beside server/
RUN pip install --no-cache-dir . && rm -rf /app/server /app/study /app/analysis /app/static

USER coachlab
VOLUME /data
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=10s \
  CMD python -c "import urllib.request,sys; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/healthz').status != 200)"
CMD ["coachlab", "serve", "--host", "0.0.0.0", "--port", "8000"]
