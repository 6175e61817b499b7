"""The channel-file format shared by the reduced solver (which writes the rigid channels it
produces) and the CFD pipeline (which solves them): schema, validation, reading and writing."""

from channel_format.channel import (SCHEMA, Channel, ChannelError, channel_from_dict,
                                    load_channel, write_channel)
from channel_format.yaml_io import FileFormatError, load_yaml, read_mapping_file

__all__ = ["SCHEMA", "Channel", "ChannelError", "FileFormatError", "channel_from_dict",
           "load_channel", "load_yaml", "read_mapping_file", "write_channel"]
