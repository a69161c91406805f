"""Opening an FMU file: checks, model description and extraction (through FMPy).

:func:`open_fmu` checks, in this order, that the file exists and is a zip
archive, that no member path escapes the FMU's folder (absolute paths,
``..`` segments, backslashes, drive letters, symbolic links), that the FMI
version is 2.0 or 3.x, and reads the model description with
``fmpy.read_model_description``. :meth:`FmuArchive.extract_for` checks that the
FMU has a binary for this platform and the requested interface, then extracts
it with ``fmpy.extract`` into a private temporary folder that is removed when the
archive object is garbage-collected.
"""

from __future__ import annotations

import os
import posixpath
import shutil
import stat
import subprocess
import sys
import tempfile
import weakref
import zipfile
from pathlib import Path
from typing import Any, Optional
from xml.etree import ElementTree

import fmpy

from .errors import FmuError

#: Interface names as used in this package and in FMPy's model description.
KINDS = {"cs": "coSimulation", "me": "modelExchange"}
KIND_TITLES = {"cs": "Co-Simulation", "me": "Model Exchange"}


def binary_folder(fmi_major: int) -> str:
    """``binaries/<platform>`` for this machine: ``linux64`` (FMI 2), ``x86_64-linux`` (FMI 3)."""
    return "binaries/" + (fmpy.platform if fmi_major == 2 else fmpy.platform_tuple)


def _escapes(name: str, info: zipfile.ZipInfo) -> Optional[str]:
    """Why a zip member would land outside the extraction folder, or None."""
    if "\\" in name:
        return "contains a backslash"
    if name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        return "is absolute"
    if ".." in name.split("/"):
        return "has a '..' segment"
    normal = posixpath.normpath(name)
    if normal.startswith("../") or normal == "..":
        return "leaves the folder"
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        return "is a symbolic link"
    return None


class FmuArchive:
    """A checked FMU file and its model description.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file.

    Attributes
    ----------
    path : Path
        The file, resolved.
    label : str
        The file name, used in messages.
    model_description : fmpy.model_description.ModelDescription
        As read by FMPy.
    fmi_major : int
        2 or 3.
    kinds : tuple of str
        The interfaces the FMU declares: ``"me"`` and/or ``"cs"``.
    """

    def __init__(self, path: Any) -> None:
        self.path = Path(path).resolve()
        self.label = self.path.name
        if not self.path.is_file():
            hint = "check the path (relative paths start at the working folder)"
            if self.path.parent.name == "fmus":
                hint += "; the paper's FMUs are built by `make -C fmus` (or `blockrc export`)"
            raise FmuError("FMU file not found", fmu=str(path), hint=hint)
        if not zipfile.is_zipfile(self.path):
            with open(self.path, "rb") as fh:
                head = fh.read(16)
            raise FmuError(
                "not an FMU: the file is not a zip archive", fmu=self.label, expected="a zip archive (an FMU is a zip file)",
                found=f"first bytes {head!r}",
            )
        with zipfile.ZipFile(self.path) as zf:
            infos = zf.infolist()
            for info in infos:
                why = _escapes(info.filename, info)
                if why:
                    raise FmuError(
                        "FMU contains a path that escapes its folder", fmu=self.label, found=f"{info.filename!r} ({why})",
                        hint="the FMU is malformed or malicious; it is not extracted",
                    )
            self.members = tuple(i.filename for i in infos)
            if "modelDescription.xml" not in self.members:
                raise FmuError("FMU has no modelDescription.xml at its top level", fmu=self.label, found=list(self.members[:8]))
            xml = zf.read("modelDescription.xml")
        version = self._fmi_version(xml)
        if version == "2.0":
            self.fmi_major = 2
        elif version.startswith("3."):
            self.fmi_major = 3
        else:
            raise FmuError("unsupported FMI version", fmu=self.label, expected="2.0 or 3.x", found=repr(version))
        try:
            self.model_description = fmpy.read_model_description(str(self.path), validate=True)
        except Exception as exc:  # noqa: BLE001 - FMPy raises plain exceptions for invalid XML
            raise FmuError("the FMU's modelDescription.xml is invalid", fmu=self.label, found=str(exc)[:400]) from exc
        md = self.model_description
        self.kinds = tuple(k for k, attr in KINDS.items() if getattr(md, attr) is not None)
        self._unzip_dir: Optional[str] = None

    def _fmi_version(self, xml: bytes) -> str:
        try:
            root = ElementTree.fromstring(xml)
        except ElementTree.ParseError as exc:
            raise FmuError("the FMU's modelDescription.xml is not XML", fmu=self.label, found=str(exc)) from exc
        return str(root.get("fmiVersion", ""))

    # ------------------------------------------------------------ binaries
    def model_identifier(self, kind: str) -> str:
        """The ``modelIdentifier`` of interface ``kind`` ("me" or "cs")."""
        return getattr(self.model_description, KINDS[kind]).modelIdentifier

    def library_member(self, kind: str) -> str:
        """Path inside the zip of the shared library this platform needs."""
        return f"{binary_folder(self.fmi_major)}/{self.model_identifier(kind)}{fmpy.sharedLibraryExtension}"

    def extract_for(self, kind: str, build_from_sources: bool = False) -> str:
        """Check the binary for ``kind`` on this platform and extract; returns the folder.

        With ``build_from_sources``, a source FMU without a binary for this
        platform is built in the extracted folder with FMPy's CMake build
        (``fmpy.build.build_platform_binary``); the FMU file is not changed.
        """
        if kind not in self.kinds:
            raise FmuError(
                f"the FMU does not implement {KIND_TITLES.get(kind, kind)}", fmu=self.label,
                expected=f"one of {[KIND_TITLES[k] for k in self.kinds]}", found=kind,
            )
        member = self.library_member(kind)
        built = self._unzip_dir is not None and (Path(self._unzip_dir) / member).is_file()
        if member not in self.members and not built:
            has_sources = any(m.startswith("sources/") and m.endswith(".c") for m in self.members)
            if not (build_from_sources and has_sources):
                present = sorted({m.split("/")[1] for m in self.members if m.startswith("binaries/") and m.count("/") >= 2})
                raise FmuError(
                    "the FMU has no binary for this platform", fmu=self.label, expected=member,
                    found=f"binaries for {present}" if present else "no binaries/ folder",
                    hint=("build_from_sources=True builds it from the FMU's sources/" if has_sources
                          else "rebuild the FMU for this platform"),
                )
        folder = self._extract()
        if not (Path(folder) / member).is_file():
            self._build(folder, member)
        return folder

    def _extract(self) -> str:
        if self._unzip_dir is None:
            folder = tempfile.mkdtemp(prefix=f"blockrc_fmu_{self.path.stem[:20]}_")
            weakref.finalize(self, shutil.rmtree, folder, True)
            try:
                fmpy.extract(str(self.path), unzipdir=folder)
            except Exception as exc:  # noqa: BLE001
                raise FmuError("the FMU could not be extracted", fmu=self.label, found=str(exc)[:300]) from exc
            self._unzip_dir = folder
        return self._unzip_dir

    def _build(self, folder: str, member: str) -> None:
        """Build the platform binary from ``sources/`` (FMPy + CMake), output captured."""
        script = "import sys; from fmpy.build import build_platform_binary; build_platform_binary(sys.argv[1])"
        proc = subprocess.run([sys.executable, "-c", script, folder], capture_output=True, text=True)
        if proc.returncode or not (Path(folder) / member).is_file():
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-6:]
            raise FmuError(
                "the FMU's sources could not be built for this platform", fmu=self.label, expected=member,
                found=" | ".join(tail)[:600] or "no binary produced", hint="fmpy.build needs cmake and a C compiler",
            )

    def __deepcopy__(self, memo: dict[int, Any]) -> "FmuArchive":
        return self  # immutable once opened; the extracted folder belongs to this object

    def __repr__(self) -> str:
        return f"FmuArchive({self.label!r}, FMI {self.fmi_major}, {'+'.join(self.kinds)})"


def open_fmu(path: Any) -> FmuArchive:
    """Open and check an FMU file; raises :class:`~blockrc.errors.FmuError`."""
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise FmuError("the FMU must be given by its path", parameter="path", expected="str or pathlib.Path",
                       found=repr(path)[:80])
    return FmuArchive(os.fspath(path))


__all__ = ["FmuArchive", "open_fmu", "binary_folder"]
