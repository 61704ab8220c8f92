# An unclosed flow list on line 8; test_scenario expects a (syntax) error.
name: bad_syntax
duration_s: 1.0
period_s: 0.001
manipulators:
  - id: master
    role: master
    coefficients: [1, -1
    mass_kg: 0.2
