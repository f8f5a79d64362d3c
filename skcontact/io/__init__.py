"""Bring your own contact data: MuJoCo simulations, ROS bags, ``.npz``, CSV and Parquet files.

* :func:`contacts_from_mujoco`, :func:`record_contacts`: contacts between bodies of a live
  MuJoCo simulation (``pip install skcontact[sim]``).
* :func:`read_rosbag_contacts`: Gazebo ``ContactsState`` (or any) messages from ROS 1 / ROS 2
  bags (``pip install skcontact[ros]``).
* :func:`save_contact_sets`, :func:`load_contact_sets`: a pickle-free ``.npz`` layout.
* :func:`to_dataframe`, :func:`from_dataframe`, :func:`read_contacts_csv`,
  :func:`write_contacts_csv`, :func:`read_contacts_parquet`, :func:`write_contacts_parquet`:
  long tables with one row per contact (pandas; Parquet needs pyarrow). Only named or
  conventionally named columns (:func:`conventional_feature_columns`) become features; every
  other column is per-sample metadata. Round trips are exact, dtypes included, or refused.

The optional packages are imported only when a function needs them.
"""

from .._contact_sets import _register_io_hooks
from ._csv import read_contacts_csv, write_contacts_csv
from ._mujoco import contacts_from_mujoco, record_contacts
from ._npz import load_contact_sets, save_contact_sets
from ._rosbag import GAZEBO_MSG_DEFINITIONS, read_rosbag_contacts
from ._table import (
    conventional_feature_columns,
    default_feature_columns,
    from_dataframe,
    read_contacts_parquet,
    to_dataframe,
    write_contacts_parquet,
)

# The thin ContactSets.save / load / from_table(DataFrame) methods delegate here.
_register_io_hooks(save=save_contact_sets, load=load_contact_sets, from_dataframe=from_dataframe)

__all__ = [
    "GAZEBO_MSG_DEFINITIONS",
    "contacts_from_mujoco",
    "conventional_feature_columns",
    "default_feature_columns",
    "from_dataframe",
    "load_contact_sets",
    "read_contacts_csv",
    "read_contacts_parquet",
    "read_rosbag_contacts",
    "record_contacts",
    "save_contact_sets",
    "to_dataframe",
    "write_contacts_csv",
    "write_contacts_parquet",
]
