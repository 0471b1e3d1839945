"""Run inside the robomimic 0.3.0 environment (tests/robomimic_env.py): load an rwsdk HDF5 export with robomimic's
own SequenceDataset, batch it with torch's DataLoader, and save every sample for the test to compare.

    python robomimic_load.py FILE.hdf5 OUT.npz '{"filter_by_attribute": null, "frame_stack": 1, "seq_length": 1}'

The JSON holds SequenceDataset keyword arguments (robomimic's defaults for the others: ``load_next_obs=True``,
``dataset_keys`` actions / rewards / dones). OUT.npz gets ``<group>/<key>`` (every batch concatenated, in index
order), ``demo`` (the demo name of each sample), ``index_in_demo``, plus ``env_type``, ``is_robosuite``.
"""

from __future__ import annotations

import json
import sys

import h5py
import numpy as np
import robomimic.envs.env_base as EB
import robomimic.utils.env_utils as EnvUtils
import robomimic.utils.obs_utils as ObsUtils
import torch.utils.data
from robomimic.utils.dataset import SequenceDataset


def main(path: str, out: str, kwargs: dict) -> None:
    with h5py.File(path, "r") as f:  # what robomimic's FileUtils.get_env_metadata_from_dataset does
        env_meta = json.loads(f["data"].attrs["env_args"])
        first = sorted(f["data"].keys(), key=lambda k: int(k[5:]))[0]
        filt = kwargs.get("filter_by_attribute")
        if filt is not None:
            first = f[f"mask/{filt}"][0].decode()
        keys = list(f[f"data/{first}/obs"].keys())
    low = [k for k in keys if not k.endswith("_image")]
    rgb = [k for k in keys if k.endswith("_image")]
    ObsUtils.initialize_obs_utils_with_obs_specs({"obs": {"low_dim": low, "rgb": rgb}})
    env_type = EnvUtils.get_env_type(env_meta=env_meta)
    ds = SequenceDataset(hdf5_path=path, obs_keys=keys, dataset_keys=("actions", "rewards", "dones"), **kwargs)
    loader = torch.utils.data.DataLoader(ds, batch_size=32, shuffle=False, num_workers=0)
    parts: dict[str, list[np.ndarray]] = {}
    for batch in loader:
        for group in ("obs", "next_obs"):
            for k, v in batch.get(group, {}).items():
                parts.setdefault(f"{group}/{k}", []).append(v.numpy())
        for k in ("actions", "rewards", "dones"):
            parts.setdefault(k, []).append(batch[k].numpy())
    demo = [ds._index_to_demo_id[i] for i in range(len(ds))]
    start = [ds._demo_id_to_start_indices[d] for d in demo]
    arrays = {k: np.concatenate(v) for k, v in parts.items()}
    np.savez(
        out,
        **arrays,
        demo=np.array(demo),
        index_in_demo=np.arange(len(ds)) - np.array(start),
        env_type=np.array(env_type),
        gym_type=np.array(EB.EnvType.GYM_TYPE),
        is_robosuite=np.array(EnvUtils.is_robosuite_env(env_meta)),
        n_demos=np.array(ds.n_demos),
    )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], json.loads(sys.argv[3]))
