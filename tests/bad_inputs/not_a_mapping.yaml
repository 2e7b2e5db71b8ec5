# BAD: the document is a list, not a mapping of keys.
- version: 1
- name: pneumatic_leg
