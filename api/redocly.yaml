# Redocly CLI's strictest built-in rule set: every warning of `recommended` is an error.
# `.ci/run` lints `api/openapi.yaml` with it; the exceptions are in .redocly.lint-ignore.yaml.
extends:
  - recommended-strict
