"""Skills of Hypothesis 2: ``S_skill``, the skill RF R' (both exit rules), M' and checks.

``from pipeline.skills import Skill, skill_states, SkillRF, SkillEnv``. See ``docs/skills.md``.
"""

from pipeline.skills.env import SkillEnv
from pipeline.skills.experience import Experience, RecordingBatch, behaviour_policy, record_rollouts
from pipeline.skills.predicate import Skill, skill_states
from pipeline.skills.rf import SkillRF

__all__ = [
    "Experience",
    "RecordingBatch",
    "Skill",
    "SkillEnv",
    "SkillRF",
    "behaviour_policy",
    "record_rollouts",
    "skill_states",
]
