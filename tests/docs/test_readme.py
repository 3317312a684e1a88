"""The README shows the gait that ships: its YAML example is `gaits/trot.yaml`, verbatim."""
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_readme_gait_example_is_the_stock_trot():
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^```yaml\n(.*?)^```$", readme, flags=re.S | re.M)
    gaits = [b for b in blocks if re.search(r"^gait: ", b, flags=re.M)]
    assert gaits == [(REPO / "gaits" / "trot.yaml").read_text(encoding="utf-8")]
