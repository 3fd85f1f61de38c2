from p2p_tamp.model.bench import FLOOR_US_PER_CLOUD, bench_encoder


def test_encoder_benchmark_reports_its_figures_and_the_code_path() -> None:
    result = bench_encoder(batch=8, repeats=2, warmup=0)
    assert result["batch"] == 8 and result["repeats"] == 2
    assert 0 < result["us_per_cloud_min"] <= result["us_per_cloud_median"]
    assert result["ratio_to_floor"] == result["us_per_cloud_median"] / FLOOR_US_PER_CLOUD
    assert "c_kernels" not in result and isinstance(result["compiled"], bool)
