import signal

from hypothesis import HealthCheck, settings

pytest_plugins = ["pytester"]

# No wall-clock limits in tests: on a busy 2-core machine hypothesis's default 200 ms deadline and its
# too-slow health check fail correct code. Every property test runs under this profile.
settings.register_profile("project", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("project")

# Ctrl-C tests (SIGINT in this process and in the commands they start) need SIGINT's default disposition. A
# run started in the background of a non-interactive shell inherits SIGINT *ignored*, and so would every
# command it starts; a handler installed here is reset to the default in child processes.
signal.signal(signal.SIGINT, signal.default_int_handler)
