"""nipath's REST microservice: a thin FastAPI shell over :func:`nipath.plan_json`."""
