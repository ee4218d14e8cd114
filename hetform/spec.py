"""The spec loader under its documented name (docs/spec.md): a re-export of :mod:`hetform.io.spec`."""

from hetform.io.spec import (  # noqa: F401
    MAX_MAGNITUDE,
    SPEC_RULES,
    load_spec,
    load_spec_text,
)
