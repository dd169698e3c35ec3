# One image for the API and every worker; docker-compose.yml picks the command.
FROM python:3.11-slim
WORKDIR /srv/psalmv
COPY pyproject.toml README.md alembic.ini ./
COPY app app
COPY workers workers
COPY migrations migrations
COPY prompts prompts
COPY benchmarks benchmarks
RUN pip install --no-cache-dir .
ENV PSALMV_DATA_DIR=/var/lib/psalmv
EXPOSE 8000
CMD ["psalmv", "serve", "--host", "0.0.0.0", "--port", "8000", "--no-workers"]
