fn main() {
    let c = tessera_shaderc::shaderc::Compiler::new().unwrap();
    let a = c.compile_into_spirv("#version 450\nvoid main(){}", tessera_shaderc::shaderc::ShaderKind::Vertex, "a.vert", "main", None).unwrap();
    println!("cargo:warning=spirv {} words", a.as_binary().len());
}
