- id: hetform-check
  name: hetform check
  description: Validate hetform formation specs (rigidity, persistence, merge order, stability).
  entry: hetform check
  language: python
  files: \.ya?ml$
