# No tracking: nothing is logged and MLflow is never imported.
enabled: false
uri: null
experiment: ${oc.select:study.name,urf-study}
sweep_id: null
