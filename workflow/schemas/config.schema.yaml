$schema: "https://json-schema.org/draft/2020-12/schema"
description: vbi workflow configuration (config/config.yaml, config/sweep.yaml, .test/config/config.yaml)
type: object
additionalProperties: false
required: [studies]
properties:
  cases_dir:
    type: string
    default: config/cases
    description: directory of the base case files
  results_dir:
    type: string
    default: results
    description: where the workflow writes
  batch_size:
    type: integer
    minimum: 1
    default: 8
    description: cases per simulate job
  roughness:
    type: object
    additionalProperties: false
    default: {}
    properties:
      start: {type: number, default: -40.0, description: "first profile position [m]"}
      length: {type: number, exclusiveMinimum: 0, default: 120.0, description: "profile length [m]"}
      tracks: {type: integer, minimum: 1, default: 2, description: number of wheel tracks}
      track_spacing: {type: number, exclusiveMinimum: 0, default: 1.8, description: "[m]"}
      waviness: {type: number, exclusiveMinimum: 0, default: 2.0, description: ISO 8608 w}
      band:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, exclusiveMinimum: 0}
        default: [0.01, 4.0]
        description: "cut-offs [cycles/m]"
      coherence: {type: number, minimum: 0, default: 4.0, description: rho_r}
      dx: {type: number, exclusiveMinimum: 0, default: 0.01, description: "sample spacing [m]"}
  studies:
    type: object
    minProperties: 1
    additionalProperties:
      type: object
      additionalProperties: false
      required: [base]
      properties:
        base: {type: string, description: base case file in cases_dir}
        set: {type: object, default: {}, description: "fixed overrides, section.key: value"}
        vary:
          type: object
          default: {}
          description: "grid: section.key -> list | {start, stop, num} | {first, count}"
          additionalProperties:
            oneOf:
              - {type: array, minItems: 1}
              - type: object
                additionalProperties: false
                required: [start, stop, num]
                properties:
                  start: {type: number}
                  stop: {type: number}
                  num: {type: integer, minimum: 1}
              - type: object
                additionalProperties: false
                required: [first, count]
                properties:
                  first: {type: integer, minimum: 0}
                  count: {type: integer, minimum: 1}
        keep_histories:
          type: boolean
          default: true
          description: write per-case time histories (false for large sweeps)
        figures:
          type: array
          items: {type: string}
          default: []
          description: figures drawn from this study (names of vbi.figures.FIGURES)
        tables:
          type: array
          items: {enum: [code_comparison]}
          default: []
          description: tables built from this study (vbi.figures.TABLES)
