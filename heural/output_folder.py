"""A run's or sweep job's output folder, checked before Hydra opens its log there (heural.cli).

Hydra makes the folder only when the job starts, and one it cannot make or write is a
traceback from inside its logging set-up; so the command-line check makes sure of it first.
"""

import os
import tempfile
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from heural.compose import one_line
from heural.errors import ConfigError


def check_output_folder(cfg: DictConfig, *keys: str) -> None:
    """Refuse a run's folder or a sweep job's (`keys` of the composed config, joined) that cannot be made or written.

    Hydra makes the folder with its parents, so its nearest existing ancestor (the folder
    itself when it exists) must be a folder in which this process can make a folder: that is
    tried, and undone, since only trying tells a read-only mount or a pseudo-filesystem
    from a writable folder when running as root. No new folder's name may be longer than the
    file system allows (a sweep's job folder is named by the job's overrides). Relative
    folders are relative to the working directory, as Hydra's (hydra.job.chdir is false).
    """
    key = "/".join(keys)
    HydraConfig.instance().set_config(cfg)
    try:
        folder = Path(*(str(OmegaConf.select(cfg, k, throw_on_missing=True)) for k in keys)).absolute()
    except OmegaConfBaseException as err:
        raise ConfigError(f"{key}: {one_line(err)}") from None
    try:
        existing = next(p for p in (folder, *folder.parents) if p.exists())
    except OSError as err:
        raise ConfigError(f"{key}={folder}: {err.strerror}") from None
    if not existing.is_dir():
        where = "is a file, not a folder" if existing == folder else f"{existing} is a file, so no folder can be made in it"
        raise ConfigError(f"{key}={folder}: {where}")
    longest = max(folder.relative_to(existing).parts, key=lambda name: len(os.fsencode(name)), default="")
    if len(os.fsencode(longest)) > os.pathconf(existing, "PC_NAME_MAX"):
        hint = ("; a job's folder is named by its overrides, and hydra.job.config.override_dirname.exclude_keys="
                "[...] leaves keys out" if len(keys) > 1 else "")
        raise ConfigError(f"{key}={folder}: the name {longest[:30]}... is longer than the file system allows "
                          f"({os.pathconf(existing, 'PC_NAME_MAX')} bytes){hint}")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".heural-", dir=existing))
    except OSError as err:
        raise ConfigError(f"{key}={folder}: cannot make a folder in {existing}: {err.strerror}") from None
