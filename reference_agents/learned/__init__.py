"""The paper's learned planner: training data from the expert demonstrations (numpy only:
``subgoals``, ``samples``, ``export``, ``data``) and the networks, training and agent
(PyTorch, the ``learn`` extra: ``model``, ``train``, ``agent``, ``run``). See
docs/environment.md, "Learnable interface"."""
