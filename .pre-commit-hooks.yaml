# The hook runs on every staged *.yaml / *.yml file; --skip-non-specs passes over the ones
# without a top-level `hetform:` key (workflows, tool configs: a one-line note each on stderr)
# instead of failing them, and --brief prints verdict lines and findings only.  Narrow it with
# `files:` / `exclude:` in your .pre-commit-config.yaml (e.g. `files: ^specs/`).
- id: hetform-check
  name: hetform check
  description: Validate hetform formation specs (rigidity, persistence, merge order, stability).
  entry: hetform check
  language: python
  files: \.ya?ml$
  args: [--brief, --skip-non-specs]
