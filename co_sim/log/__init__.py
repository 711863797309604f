"""MCAP run logs, ROS 2 bags: step layout, schemas, Foxglove scene, writer and reader.

One module per topic:

- :mod:`.step_layout`: the per-step record, its fields, CDR bytes and numpy layouts;
- :mod:`.schemas`: metadata record names, topics, schema names and ROS 2 schemas;
- :mod:`.ros2`: the channels' CDR messages encoded and decoded (older JSON ones read);
- :mod:`.chunks`: the MCAP writer that builds each chunk at once;
- :mod:`.writer`: the run log writer, one ``log.mcap`` per run;
- :mod:`.scan`: reading an MCAP log record by record, every CRC and index checked;
- :mod:`.reader`: a run log read back (its ``run`` and ``result`` records, its steps);
- :mod:`.tools`: info, recovery of a cut-off log, CSV export, comparisons;
- :mod:`.scene`: what Foxglove's 3D panel shows (the ``/tf`` frames, the vehicle's scene);
- :mod:`.foxglove_layout`: the Foxglove layout, one series per thruster of the vehicle;
- :mod:`.ardusub`: ArduSub dive logs (MAVLink ``.tlog``, dataflash ``.BIN``) read in.
"""

from co_sim.log.reader import RunLog, check_mcap_file, open_log, read_run_log
from co_sim.log.scene import hull_radius, thruster_positions
from co_sim.log.schemas import (
    COMMAND_DELAY_KEY,
    FDI_SCHEMA,
    FDI_TOPIC,
    LINEAR_ALGEBRA_KEY,
    RESULT_RECORD,
    RUN_RECORD,
    SCENE_TOPIC,
    SCENE_UPDATE_SCHEMA,
    STEP_SCHEMA,
    STEP_SCHEMA_NAME,
    STEP_TOPIC,
    TF_SCHEMA,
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
    "TF_SCHEMA",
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
    "open_log",
]
