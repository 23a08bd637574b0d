fn main() {
    println!("wingfarm");
}
