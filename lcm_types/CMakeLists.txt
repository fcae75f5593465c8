# lcm_types: LCM message definitions, generated with lcm-gen at build time - issue 4.
