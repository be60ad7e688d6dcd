# Parameters of ico_node.
/**/ico_node:
  ros__parameters:
    mu: 0.35               # learning rate (the paper's value)
    rho0: 1.0              # fixed weight of the reflex input u0 = US
    rho1_initial: 0.0      # rho1 at first start and after ~/reset
    learning_enabled: true
    weight_file: ""        # e.g. /home/me/.amos/rho1.json; empty = rho1 is not stored
