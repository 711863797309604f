"""MCAP run logs: the step layout, the channels' schemas, the Foxglove scene, writer and reader."""

from co_sim.log.reader import RunLog, check_mcap_file, read_run_log
from co_sim.log.scene import hull_radius, thruster_positions
from co_sim.log.schemas import (
    COMMAND_DELAY_KEY,
    FDI_SCHEMA,
    FDI_TOPIC,
    FRAME_TRANSFORM_SCHEMA,
    LINEAR_ALGEBRA_KEY,
    RESULT_RECORD,
    RUN_RECORD,
    SCENE_TOPIC,
    SCENE_UPDATE_SCHEMA,
    STEP_SCHEMA,
    STEP_SCHEMA_NAME,
    STEP_TOPIC,
    TF_TOPIC,
)
from co_sim.log.step_layout import (
    LOG_FORMAT_VERSION,
    STEP_DTYPE,
    STEP_FIELDS,
    STEP_RECORD_DTYPE,
    StepRecord,
    check_step_layout,
    decode_step,
    encode_step,
    new_step_records,
    step_messages,
)
from co_sim.log.writer import RunLogWriter

__all__ = [
    "LOG_FORMAT_VERSION",
    "RUN_RECORD",
    "RESULT_RECORD",
    "COMMAND_DELAY_KEY",
    "LINEAR_ALGEBRA_KEY",
    "STEP_TOPIC",
    "TF_TOPIC",
    "FDI_TOPIC",
    "SCENE_TOPIC",
    "STEP_SCHEMA_NAME",
    "STEP_SCHEMA",
    "FRAME_TRANSFORM_SCHEMA",
    "FDI_SCHEMA",
    "SCENE_UPDATE_SCHEMA",
    "STEP_FIELDS",
    "StepRecord",
    "STEP_DTYPE",
    "STEP_RECORD_DTYPE",
    "check_step_layout",
    "new_step_records",
    "step_messages",
    "encode_step",
    "decode_step",
    "thruster_positions",
    "hull_radius",
    "RunLogWriter",
    "RunLog",
    "read_run_log",
    "check_mcap_file",
]
