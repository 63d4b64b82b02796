"""An mp4 path that cannot be written is a one-line CalfarmError before ffmpeg starts."""

import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.sim import Simulator, VideoRecorder


@pytest.mark.parametrize(
    "path, why",
    [("/proc/calfarm-missing/v.mp4", "does not exist"), ("/proc/v.mp4", "cannot record the video")],
)
def test_unwritable_video_path_is_refused_without_ffmpeg_noise(robot, path, why):
    sim = Simulator(robot)
    with pytest.raises(CalfarmError, match=why) as info:
        VideoRecorder(sim, path)
    assert "ffmpeg" not in str(info.value).lower().replace("ffmpeg failed to start", "")
