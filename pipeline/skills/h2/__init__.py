"""The Hypothesis 2 judgement: measures against the simulator, checks, the verdict."""
