from hypothesis import HealthCheck, settings

pytest_plugins = ["pytester"]

# No wall-clock limits in tests: on a busy 2-core machine hypothesis's default 200 ms deadline and its
# too-slow health check fail correct code. Every property test runs under this profile.
settings.register_profile("project", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("project")
