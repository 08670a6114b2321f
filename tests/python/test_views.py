"""Volume.data is a zero-copy view that outlives the Volume object, and nothing leaks."""

import gc
import sys
import weakref

import numpy as np

import volsample as vs
from volsample import _core


def small():
    return vs.voxelize({"grid": {"dims": [24, 20, 16]},
                        "objects": [{"type": "sphere", "center": [12, 10, 8], "radius": 6}]})


def address(a):
    return a.__array_interface__["data"][0]


def test_views_share_the_voxels():
    vol = small()
    a, b = vol.data, vol.data
    assert address(a) == address(b) and np.shares_memory(a, b)
    assert np.asarray(a) is a
    assert np.shares_memory(np.asarray(vol), a)
    assert a.base is not None and not a.flags.owndata
    assert a.nbytes == vol.nbytes == 24 * 20 * 16
    # Writes through one view are seen through another (and by save()).
    a[0, 0, 0] = 7
    assert vol.data[0, 0, 0] == 7


def test_view_outlives_the_volume_and_is_freed_after():
    gc.collect()
    before = _core._live_volume_count()
    vol = small()
    expected = vol.data.copy()
    view = vol.data
    ref = weakref.ref(vol)
    assert _core._live_volume_count() == before + 1
    del vol
    gc.collect()
    assert ref() is None  # the Python Volume is gone ...
    assert _core._live_volume_count() == before + 1  # ... but the voxels are kept by the view
    garbage = [np.full((24, 20, 16), 99, np.uint8) for _ in range(20)]  # reuse freed memory
    np.testing.assert_array_equal(view, expected)
    del garbage
    sub = view[2:10, 3:9, 1:5]  # a view of the view keeps it too
    del view
    gc.collect()
    assert _core._live_volume_count() == before + 1
    np.testing.assert_array_equal(sub, expected[2:10, 3:9, 1:5])
    del sub
    gc.collect()
    assert _core._live_volume_count() == before


def test_no_leak_over_many_calls():
    gc.collect()
    before = _core._live_volume_count()
    for _ in range(50):
        v = small()
        d = v.data
        _ = v.density(), v.affine, v.metadata
        del v, d
    gc.collect()
    assert _core._live_volume_count() == before


def test_refcounts_stay_put():
    vol = small()
    rc = sys.getrefcount(vol)
    views = [vol.data for _ in range(10)]
    assert sys.getrefcount(vol) == rc  # views hold the voxels, not the Python object
    del views
    gc.collect()
    assert sys.getrefcount(vol) == rc
