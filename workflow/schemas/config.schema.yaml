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
    default: 60
    description: "cases per simulate job (a job's start-up, imports and the first calls of the compiled kernels, is shared by its cases and costs more than a paper case: 60 puts each paper study in one job; a study may give its own)"
  roughness:
    type: object
    additionalProperties: false
    default: {}
    # the profile keys of a case's road section (track_spacing ... dx) have no default here: left
    # out, they are the case schema's (vbi.case.road_defaults, src/vbi/schemas/case.schema.json)
    properties:
      start: {type: number, default: -40.0, description: "first profile position [m]"}
      length: {type: number, exclusiveMinimum: 0, default: 120.0, description: "profile length [m]"}
      tracks: {type: integer, minimum: 1, default: 2, description: number of wheel tracks}
      track_spacing: {type: number, exclusiveMinimum: 0, description: "[m]; default: the case schema's road.track_spacing"}
      waviness: {type: number, exclusiveMinimum: 0, description: "ISO 8608 w [1]; default: the case schema's road.waviness"}
      band:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, exclusiveMinimum: 0}
        description: "cut-offs n1, n2 [cycles/m]; default: the case schema's road.band"
      coherence: {type: number, minimum: 0, description: "rho_r [1]; default: the case schema's road.coherence"}
      dx: {type: number, exclusiveMinimum: 0, description: "sample spacing [m]; default: the case schema's road.dx"}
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
          description: "grid: section.key -> list | {start, stop, num} | {first, count}; list items may be lists or mappings (whole damage states)"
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
        sample:
          type: object
          additionalProperties: false
          required: [count, keys]
          description: "passes with drawn case keys (vbi.study.sample_values): count passes of each grid point, one dimension pass"
          properties:
            count: {type: integer, minimum: 1, description: passes per grid point}
            seed: {type: integer, minimum: 0, default: 0, description: "seed of every draw (numpy PCG64; key i draws from SeedSequence(seed, spawn_key=(i,)))"}
            keys:
              type: object
              minProperties: 1
              description: "section.key -> {distribution, its parameters}, drawn in the order written"
              additionalProperties:
                type: object
                required: [distribution]
                properties:
                  distribution: {enum: [normal, uniform, uniform_integer, sequence]}
                allOf:
                  - if: {properties: {distribution: {const: normal}}}
                    then:
                      additionalProperties: false
                      required: [mean, std]
                      properties:
                        distribution: {}
                        mean: {type: number}
                        std: {type: number, minimum: 0}
                  - if: {properties: {distribution: {const: uniform}}}
                    then:
                      additionalProperties: false
                      required: [low, high]
                      properties:
                        distribution: {}
                        low: {type: number, description: "low <= value < high"}
                        high: {type: number}
                  - if: {properties: {distribution: {const: uniform_integer}}}
                    then:
                      additionalProperties: false
                      required: [low, high]
                      properties:
                        distribution: {}
                        low: {type: integer, description: "integers, low <= value <= high"}
                        high: {type: integer}
                  - if: {properties: {distribution: {const: sequence}}}
                    then:
                      additionalProperties: false
                      required: [first]
                      properties:
                        distribution: {}
                        first: {type: integer, description: "pass n gets first + n (a new seed each pass)"}
        signals:
          type: object
          additionalProperties: false
          required: [variables, positions]
          description: "a drive-by dataset (vbi.study.pass_signals): signals of one contact on the deck at fixed positions, instead of histories (keep_histories: false)"
          properties:
            variables:
              type: array
              minItems: 1
              items: {type: string}
              description: result variables on time (and contact), e.g. measured_contact_point_response
            positions: {type: integer, minimum: 2, description: "positions x / L = (i + 1/2) / positions along the deck"}
            contact: {type: string, description: "label of the contact (default: the first)"}
        batch_size:
          type: integer
          minimum: 1
          description: cases per simulate job of this study (default the config's batch_size)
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
          items: {enum: [code_comparison, identified_frequency]}
          default: []
          description: tables built from this study (vbi.figures.TABLES)
