"""Generated documentation blocks: rewritten between their markers, the prose around them kept."""

from pingpong_irl.fileio import replace_block


def test_a_block_is_replaced_between_its_markers_and_appended_when_absent(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# Title\n\nprose before\n\n<!-- begin t -->\n\nold\n\n<!-- end t -->\n\nprose after\n")
    replace_block(page, "<!-- begin t -->", "<!-- end t -->", ["new 1", "new 2"])
    assert page.read_text() == ("# Title\n\nprose before\n\n<!-- begin t -->\n\nnew 1\nnew 2\n\n<!-- end t -->\n\n"
                                "prose after\n")
    replace_block(page, "<!-- begin u -->", "<!-- end u -->", ["other"])
    assert page.read_text().endswith("prose after\n\n<!-- begin u -->\n\nother\n\n<!-- end u -->\n")
